// Kernel benchmark on the paper's workload: 4096 sampled source points
// against a full KITTI scan (or a synthetic one of the same size). Two
// like-for-like comparisons in one run, each labelled for what it counts:
//  - brute force: the OpenCL brute-force kernel against a native
//    AVX-512/OpenMP loop with the same exact arithmetic, in distance
//    evaluations (source x target pairs) per second;
//  - grid search (the default): the OpenCL grid kernel against the cpu
//    backend's grid, in queries (source points answered) per second, with
//    every call moved 0.5 m from the last so no match cache can answer.
// Prints numbers; asserts nothing.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <vector>

#include "backend/cpu_grid_backend.h"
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
// Alternates between two poses 0.5 m apart: farther than any cached match's
// certificate reaches at r = 1 m, so every query is searched.
Eigen::Matrix4f pose(int call) {
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  T(0, 3) = (call % 2) ? 0.25f : -0.25f;
  return T;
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
  const double pairs = double(source.size()) * double(target.size()), queries = double(source.size());
  std::printf("workload: %s, max distance 1 m\n", workload.c_str());

  // Brute force, both sides: every source point against every target point.
  BackendOptions brute_options;
  brute_options.search = "brute";
  OpenClBackend brute(brute_options);
  brute.setTarget(target);
  brute.setSource(source);
  const bench::SoaTarget soa = bench::toSoa(target.data(), target.size());
  std::vector<int> index(source.size());
  std::vector<float> d2(source.size());
  brute.moments(Eigen::Matrix4f::Identity(), 1.0);  // warm-up
  std::vector<double> kernel, call, native;
  for (int r = 0; r < repeats; ++r) {  // interleaved, so drift hits both
    brute.moments(Eigen::Matrix4f::Identity(), 1.0);
    kernel.push_back(brute.lastKernelMs());
    call.push_back(brute.lastCallMs());
    const auto t0 = std::chrono::steady_clock::now();
    bench::nativeNearest(soa, source.data(), source.size(), index.data(), d2.data(), 0);
    native.push_back(ms(t0));
  }
  double k = median(kernel), c = median(call), n = median(native);
  std::printf("device: %s\n\n", brute.description().c_str());
  std::printf("Brute force (G pairs/s: distance evaluations, source x target per second)\n\n");
  std::printf("| engine | ms/iteration | G pairs/s |\n|---|---|---|\n");
  std::printf("| opencl brute kernel (device time) | %.2f | %.2f |\n", k, pairs / k / 1e6);
  std::printf("| opencl brute call (enqueue + read-back) | %.2f | %.2f |\n", c, pairs / c / 1e6);
  std::printf("| native AVX-512 + OpenMP brute loop, same arithmetic | %.2f | %.2f |\n\n", n, pairs / n / 1e6);
  std::printf("opencl brute call / native brute loop, pairs per second: %.0f%%\n", 100 * n / c);
  std::printf("host overhead per brute-force call: %.3f ms (%.2f%% of the call)\n\n", c - k, 100 * (c - k) / c);

  // Grid search, both sides: exact within 1 m, every query searched.
  OpenClBackend grid({});
  CpuGridBackend cpu({});
  for (Backend* b : {static_cast<Backend*>(&grid), static_cast<Backend*>(&cpu)}) {
    b->setTarget(target);
    b->setSource(source);
    b->moments(pose(0), 1.0);  // warm-up: the grid built
  }
  kernel.clear(), call.clear(), native.clear();
  for (int r = 1; r <= repeats; ++r) {
    grid.moments(pose(r), 1.0);
    kernel.push_back(grid.lastKernelMs());
    call.push_back(grid.lastCallMs());
    const auto t0 = std::chrono::steady_clock::now();
    cpu.moments(pose(r), 1.0);
    native.push_back(ms(t0));
  }
  k = median(kernel), c = median(call), n = median(native);
  std::printf("Grid search (M queries/s: source points answered per second; each call 0.5 m from the last)\n\n");
  std::printf("| engine | ms/iteration | M queries/s |\n|---|---|---|\n");
  std::printf("| opencl grid kernel (device time) | %.2f | %.2f |\n", k, queries / k / 1e3);
  std::printf("| opencl grid call (enqueue + read-back) | %.2f | %.2f |\n", c, queries / c / 1e3);
  std::printf("| cpu backend grid, same search | %.2f | %.2f |\n\n", n, queries / n / 1e3);
  std::printf("cpu: %s\n", cpu.description().c_str());
  std::printf("opencl grid call / cpu grid, queries per second: %.0f%%\n", 100 * n / c);
  return 0;
}
