// The bad-input catalogue, concurrency, determinism and long runs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/LU>
#include <fstream>
#include <limits>
#include <thread>

#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

IterativeClosestPoint paper(const std::string& backend, const BackendOptions& o = {}) {
  IterativeClosestPoint icp(backend, o);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  return icp;
}

class Catalogue : public ::testing::TestWithParam<std::string> {};

TEST_P(Catalogue, OneOrTwoPointsAreTooFewCorrespondences) {
  for (std::size_t n : {1, 2}) {
    IterativeClosestPoint icp = paper(GetParam());
    std::vector<Eigen::Vector3f> pts;
    for (std::size_t i = 0; i < n; ++i) pts.emplace_back(float(i), 0, 0);
    icp.setInputSource(pts);
    icp.setInputTarget(pts);
    EXPECT_EQ(icp.align(), Eigen::Matrix4f::Identity());
    EXPECT_EQ(icp.getStopReason(), StopReason::NotEnoughCorrespondences);
    EXPECT_FALSE(icp.hasConverged());
  }
}

TEST_P(Catalogue, IdenticalPointsAreDegenerate) {
  IterativeClosestPoint icp = paper(GetParam());
  icp.setInputSource(std::vector<Eigen::Vector3f>(50, Eigen::Vector3f(1, 2, 3)));
  icp.setInputTarget(std::vector<Eigen::Vector3f>(50, Eigen::Vector3f(1, 2, 3.1f)));
  const Eigen::Matrix4f T = icp.align();
  EXPECT_EQ(icp.getStopReason(), StopReason::Degenerate);
  EXPECT_FALSE(icp.hasConverged());
  EXPECT_TRUE(T.allFinite());
}

TEST_P(Catalogue, PlanarCloudsGiveAFiniteRigidAnswer) {
  std::vector<Eigen::Vector3f> plane;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) plane.emplace_back(0.1f * i, 0.1f * j, 0);
  IterativeClosestPoint icp = paper(GetParam());
  icp.setInputSource(transformed(PointCloud(plane), rigidMotion(0.01, 0, 0, {0.02, 0.01, 0})));
  icp.setInputTarget(plane);
  const Eigen::Matrix4f T = icp.align();
  EXPECT_TRUE(T.allFinite());
  EXPECT_NEAR(T.block(0, 0, 3, 3).determinant(), 1.0f, 1e-4f);
  EXPECT_TRUE(icp.hasConverged());
}

TEST_P(Catalogue, HugeCoordinatesAndNonRigidGuessesAreRefused) {
  IterativeClosestPoint icp = paper(GetParam());
  try {
    icp.setInputTarget(PointCloud({{1e30f, 0, 0}, {1e30f, 1, 0}, {1e30f, 0, 1}}));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("over 1e6 m"), std::string::npos) << e.what();
  }
  const PointCloud c = sampleStreetScene(500, 1, 1);
  icp.setInputTarget(c);
  icp.setInputSource(c);
  Eigen::Matrix4f scaled = Eigen::Matrix4f::Identity() * 2.0f;
  scaled(3, 3) = 1;
  icp.setTransformationMatrix(scaled);
  EXPECT_THROW(icp.align(), std::invalid_argument);
  Eigen::Matrix4f mirror = Eigen::Matrix4f::Identity();
  mirror(0, 0) = -1;
  icp.setTransformationMatrix(mirror);
  EXPECT_THROW(icp.align(), std::invalid_argument);
}

TEST_P(Catalogue, SourceLargerThanTarget) {
  IterativeClosestPoint icp = paper(GetParam());
  icp.setInputTarget(sampleStreetScene(2000, 1, 1));
  icp.setInputSource(sampleStreetScene(8000, 1, 2));
  icp.align();
  EXPECT_TRUE(icp.hasConverged());
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Catalogue, ::testing::ValuesIn(test::runnableBackends()),
                         [](const auto& info) { return info.param; });

struct Outcome {
  Eigen::Matrix4f T;
  int iterations;
  bool operator==(const Outcome& o) const { return T == o.T && iterations == o.iterations; }
};

Outcome alignOnce(const std::string& backend, const PointCloud& src, const PointCloud& tgt,
                  const BackendOptions& o = {}) {
  IterativeClosestPoint icp = paper(backend, o);
  icp.setInputSource(src);
  icp.setInputTarget(tgt);
  const Eigen::Matrix4f T = icp.align();
  return {T, icp.getIterations()};
}

TEST(Concurrency, ThreadsSharingADeviceGetTheSequentialResults) {
  const PointCloud target = sampleStreetScene(30000, 2, 1);
  std::vector<PointCloud> sources;
  for (int k = 0; k < 4; ++k)
    sources.push_back(transformed(sampleStreetScene(2000, 2, 10 + k), rigidMotion(0.01 * k, 0, 0, {0.1 * k, 0, 0})));
  for (const auto& backend : test::runnableBackends()) {
    std::vector<Outcome> sequential, parallel(sources.size());
    for (const auto& s : sources) sequential.push_back(alignOnce(backend, s, target));
    std::vector<std::thread> threads;
    for (std::size_t k = 0; k < sources.size(); ++k)
      threads.emplace_back([&, k] { parallel[k] = alignOnce(backend, sources[k], target); });
    for (auto& t : threads) t.join();
    for (std::size_t k = 0; k < sources.size(); ++k) EXPECT_TRUE(parallel[k] == sequential[k]) << backend << " " << k;
  }
}

TEST(Determinism, BitIdenticalAcrossRunsThreadsWorkGroupsAndBackends) {
  const PointCloud target = sampleStreetScene(30000, 3, 1);
  const PointCloud source = transformed(sampleStreetScene(3000, 3, 2), rigidMotion(0.02, 0, 0, {0.2, 0.1, 0}));
  const Outcome ref = alignOnce("cpu", source, target);
  for (int threads : {1, 2, 3}) {
    BackendOptions o;
    o.threads = threads;
    EXPECT_TRUE(alignOnce("cpu", source, target, o) == ref) << threads << " threads";
  }
  EXPECT_TRUE(alignOnce("cpu", source, target) == ref) << "second run";
  for (const auto& backend : test::runnableBackends())
    if (backend == "opencl")
      for (std::size_t wg : {1, 4, 16})
        for (const char* search : {"grid", "brute"}) {
          BackendOptions o;
          o.work_group_size = wg;
          o.search = search;
          EXPECT_TRUE(alignOnce(backend, source, target, o) == ref) << search << " work-group " << wg;
        }
  EXPECT_TRUE(alignOnce("flann", source, target) == ref) << "flann";
}

// The seq 07 pair from rest, the paper's workload: equidistant targets occur
// here (ties go to the lowest index on every backend), and every backend
// gives the same transform, bit for bit.
TEST(Determinism, BitIdenticalAcrossBackendsOnARealKittiPair) {
  FPPS_REQUIRE_FILE(test::kittiScan("07", 1));
  const PointCloud target = readCloud(test::kittiScan("07", 0));
  const PointCloud source = randomSample(readCloud(test::kittiScan("07", 1)), 4096, 1);
  const Outcome ref = alignOnce("flann", source, target);
  EXPECT_GT(ref.iterations, 1);
  for (const auto& backend : test::runnableBackends())
    EXPECT_TRUE(alignOnce(backend, source, target) == ref) << backend << "\n"
                                                           << alignOnce(backend, source, target).T << "\n"
                                                           << ref.T;
}

std::size_t residentKiB() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * std::size_t(sysconf(_SC_PAGESIZE)) / 1024;
}

TEST(LongRun, HundredsOfAlignmentsDoNotGrowMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "under AddressSanitizer resident memory measures its quarantine; LeakSanitizer checks leaks in "
                  "this build, and the plain build runs this test";
#endif
  for (const auto& backend : test::runnableBackends()) {
    IterativeClosestPoint icp = paper(backend);
    std::size_t after_warmup = 0;
    for (int frame = 0; frame < 300; ++frame) {
      icp.setInputTarget(sampleStreetScene(20000, 4, 2 * frame + 1));
      icp.setInputSource(sampleStreetScene(1000, 4, 2 * frame + 2));
      icp.align();
      if (frame == 50) after_warmup = residentKiB();
    }
    const std::size_t now = residentKiB(), growth = now > after_warmup ? now - after_warmup : 0;
    std::cout << "[long run] " << backend << ": resident memory grew " << growth << " KiB over 250 frames\n";
    EXPECT_LT(growth, 8u * 1024) << backend;
  }
}

}  // namespace
}  // namespace fpps
