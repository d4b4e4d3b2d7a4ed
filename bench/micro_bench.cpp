// Google Benchmark cases for each kernel and structure: brute-force pairs/s
// of the OpenCL kernel and of the native loop, grid and tree builds, grid
// queries, and the fixed-point moments reduction. Numbers, no assertions.
#include <benchmark/benchmark.h>

#include "backend/opencl/opencl_backend.h"
#include "cloud/target_grid.h"
#include "fpps/fixed_point_moments.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "native_bruteforce.h"

using namespace fpps;

namespace {
const PointCloud& target() {
  static const PointCloud t = sampleStreetScene(122000, 7, 1);
  return t;
}
const PointCloud& source() {
  static const PointCloud s = sampleStreetScene(4096, 7, 2);
  return s;
}

void pairsCounter(benchmark::State& state) {
  state.counters["pairs/s"] = benchmark::Counter(double(source().size()) * double(target().size()),
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

void BM_OpenClKernel(benchmark::State& state, const char* search) {
  BackendOptions o;
  o.search = search;
  OpenClBackend cl(o);
  cl.setTarget(target());
  cl.setSource(source());
  cl.moments(Eigen::Matrix4f::Identity(), 1.0);  // the grid built before the timing
  for (auto _ : state) benchmark::DoNotOptimize(cl.moments(Eigen::Matrix4f::Identity(), 1.0));
  pairsCounter(state);
}
BENCHMARK_CAPTURE(BM_OpenClKernel, brute, "brute")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_OpenClKernel, grid, "grid")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_NativeBruteForce(benchmark::State& state) {
  const auto soa = bench::toSoa(target().data(), target().size());
  std::vector<int> index(source().size());
  std::vector<float> d2(source().size());
  for (auto _ : state) bench::nativeNearest(soa, source().data(), source().size(), index.data(), d2.data(), 0);
  pairsCounter(state);
}
BENCHMARK(BM_NativeBruteForce)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GridBuild(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(buildTargetGrid(target(), 1.0, int(state.range(0))));
}
BENCHMARK(BM_GridBuild)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_BackendQuery(benchmark::State& state, const char* name) {
  auto b = makeBackend(name);
  b->setTarget(target());
  b->setSource(source());
  b->moments(Eigen::Matrix4f::Identity(), 1.0);  // the grid built before the timing
  for (auto _ : state) benchmark::DoNotOptimize(b->moments(Eigen::Matrix4f::Identity(), 1.0));
}
BENCHMARK_CAPTURE(BM_BackendQuery, flann, "flann")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_BackendQuery, cpu_grid, "cpu")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TreeBuild(benchmark::State& state) {
  for (auto _ : state) {
    auto b = makeBackend("flann");
    b->setTarget(target());
  }
}
BENCHMARK(BM_TreeBuild)->Unit(benchmark::kMillisecond);

void BM_MomentsReduction(benchmark::State& state) {
  const FixedPointScales k = FixedPointScales::choose(Eigen::Vector3f::Zero(), 100, 1.0, source().size());
  for (auto _ : state) {
    FixedPointSums sums{};
    for (std::size_t i = 0; i < source().size(); ++i)
      addFixedPoint(sums, k, source().data() + 4 * i, source().data() + 4 * i, 0.01f);
    benchmark::DoNotOptimize(sums);
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(source().size()));
}
BENCHMARK(BM_MomentsReduction);
}  // namespace

BENCHMARK_MAIN();
