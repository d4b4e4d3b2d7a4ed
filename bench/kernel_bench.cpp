// Brute-force kernel benchmark on the paper's workload: 4096 sampled source
// points against a full KITTI scan (or a synthetic one of the same size),
// the OpenCL kernel next to a native AVX-512/OpenMP loop with the same exact
// arithmetic, in one run. Prints numbers; asserts nothing.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <vector>

#include "backend/opencl/opencl_backend.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "native_bruteforce.h"

using namespace fpps;

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
double ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "";
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 7;
  PointCloud target, source;
  std::string workload;
  try {
    target = readCloud(dir + "/kitti/sequences/07/velodyne/000000.bin");
    source = randomSample(readCloud(dir + "/kitti/sequences/07/velodyne/000001.bin"), 4096, 1);
    workload = "KITTI 07 frame 1 (4096 sampled) vs frame 0";
  } catch (const std::exception&) {
    target = sampleStreetScene(122000, 7, 1);
    source = sampleStreetScene(4096, 7, 2);
    workload = "synthetic street scene, 4096 vs 122000 points (pass the data dir for KITTI)";
  }
  const double pairs = double(source.size()) * double(target.size());
  std::printf("workload: %s\n", workload.c_str());

  OpenClBackend cl({});
  cl.setTarget(target);
  cl.setSource(source);
  const bench::SoaTarget soa = bench::toSoa(target.data(), target.size());
  std::vector<int> index(source.size());
  std::vector<float> d2(source.size());
  cl.accumulate(Eigen::Matrix4f::Identity(), 1.0);  // warm-up
  std::vector<double> kernel, call, native;
  for (int r = 0; r < repeats; ++r) {  // interleaved, so drift hits both
    cl.accumulate(Eigen::Matrix4f::Identity(), 1.0);
    kernel.push_back(cl.lastKernelMs());
    call.push_back(cl.lastCallMs());
    const auto t0 = std::chrono::steady_clock::now();
    bench::nativeNearest(soa, source.data(), source.size(), index.data(), d2.data(), 0);
    native.push_back(ms(t0));
  }
  const double k = median(kernel), c = median(call), n = median(native);
  std::printf("device: %s\n\n", cl.description().c_str());
  std::printf("| engine | ms/iteration | G pairs/s | frame @50 it (ms) |\n|---|---|---|---|\n");
  std::printf("| opencl kernel (device time) | %.2f | %.2f | %.0f |\n", k, pairs / k / 1e6, 50 * c);
  std::printf("| opencl call (enqueue + read-back) | %.2f | %.2f | |\n", c, pairs / c / 1e6);
  std::printf("| native AVX-512 + OpenMP, same arithmetic | %.2f | %.2f | %.0f |\n\n", n, pairs / n / 1e6, 50 * n);
  std::printf("opencl / native pairs per second: %.0f%%\n", 100 * n / c);
  std::printf("host overhead per iteration: %.3f ms (%.2f%% of the call)\n", c - k, 100 * (c - k) / c);
  return 0;
}
