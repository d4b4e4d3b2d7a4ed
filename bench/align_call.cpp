// The C++ side of bench/python_overhead.py: the same calls a Python user's
// set_target + align make (setInputTarget, setInputSource, align, the
// inlier RMSE), timed per pair, median over repeats.
//   fpps_align_call SEQUENCE_DIR [REPEATS]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/sequence.h"

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  const fpps::Sequence seq = fpps::readSequence(argv[1]);
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  fpps::IterativeClosestPoint icp("cpu");
  icp.setSettings(fpps::IcpSettings{});  // the paper's protocol
  std::vector<double> ms;
  for (std::size_t i = 0; i + 1 < seq.scans.size(); ++i) {
    const fpps::PointCloud target = fpps::readCloud(seq.scans[i]);
    const fpps::PointCloud source = fpps::randomSample(fpps::readCloud(seq.scans[i + 1]), 4096, 1);
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      icp.setInputTarget(target);
      icp.setInputSource(source);
      icp.align();
      volatile double rmse = std::sqrt(icp.getFitnessScore(1.0));
      (void)rmse;
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::nth_element(ms.begin(), ms.begin() + long(ms.size() / 2), ms.end());
  std::cout << ms[ms.size() / 2] << "\n";
}
