// ICP behaviour, run against every backend this build has.
#include "fpps/icp.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/sequence.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

double translationError(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) {
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}
double rotationErrorDeg(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) {
  const Eigen::Matrix3d R = (a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>()).cast<double>();
  return Eigen::AngleAxisd(R).angle() * 180 / M_PI;
}

class Icp : public ::testing::TestWithParam<std::string> {
 protected:
  IterativeClosestPoint make() const { return IterativeClosestPoint(GetParam()); }
  static void paperSettings(IterativeClosestPoint& icp) {
    icp.setMaximumIterations(50);
    icp.setMaxCorrespondenceDistance(1.0);
    icp.setTransformationEpsilon(1e-5);
  }
};

TEST_P(Icp, RecoversAKnownMotionOfTheSameSurfaces) {
  const PointCloud target = sampleStreetScene(40000, 3, 1, 0.0f);
  // The source is a subset of the target moved by truth^-1: the exact answer is truth.
  const Eigen::Matrix4f truth = rigidMotion(0.02, 0.003, -0.002, {0.3, -0.1, 0.02});
  const PointCloud source = transformed(randomSample(target, 3000, 5), Eigen::Matrix4f(truth.inverse()));
  IterativeClosestPoint icp = make();
  paperSettings(icp);
  icp.setTransformationEpsilon(1e-10);
  icp.setMaximumIterations(100);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  const Eigen::Matrix4f T = icp.align();
  EXPECT_TRUE(icp.hasConverged());
  EXPECT_LT(translationError(T, truth), 1e-3);
  EXPECT_LT(rotationErrorDeg(T, truth), 1e-2);
}

TEST_P(Icp, IdentityStaysIdentityAndPureTranslationIsRecovered) {
  const PointCloud target = sampleStreetScene(20000, 4, 1, 0.0f);
  const PointCloud src = randomSample(target, 2000, 9);
  IterativeClosestPoint icp = make();
  paperSettings(icp);
  icp.setInputSource(src);
  icp.setInputTarget(target);
  EXPECT_LT(translationError(icp.align(), Eigen::Matrix4f::Identity()), 1e-6);
  EXPECT_TRUE(icp.hasConverged());
  EXPECT_EQ(icp.getStopReason(), StopReason::Transformation);
  EXPECT_EQ(icp.getIterations(), 1);

  const Eigen::Matrix4f shift = rigidMotion(0, 0, 0, {0.12, 0.05, -0.03});
  icp.setInputSource(transformed(src, Eigen::Matrix4f(shift.inverse())));
  icp.setTransformationEpsilon(1e-12);
  EXPECT_LT(translationError(icp.align(), shift), 1e-4);
}

TEST_P(Icp, InitialGuessIsAppliedOnceBeforeTheFirstSearch) {
  const PointCloud target = sampleStreetScene(20000, 4, 1, 0.0f);
  const Eigen::Matrix4f truth = rigidMotion(0.0, 0, 0, {3.0, 0, 0});  // too far for 1 m without a guess
  const PointCloud source = transformed(randomSample(target, 2000, 2), Eigen::Matrix4f(truth.inverse()));
  IterativeClosestPoint icp = make();
  paperSettings(icp);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.setTransformationMatrix(rigidMotion(0, 0, 0, {2.95, 0.02, 0}));
  PointCloud output;
  const Eigen::Matrix4f T = icp.align(output);
  EXPECT_LT(translationError(T, truth), 1e-3);
  ASSERT_EQ(output.size(), source.size());
  EXPECT_TRUE(output.point(0).isApprox((T * source.point(0).homogeneous()).head<3>()));
}

TEST_P(Icp, FewerThanThreeCorrespondencesIsNotConvergedAndKeepsTheGuess) {
  IterativeClosestPoint icp = make();
  paperSettings(icp);
  icp.setInputTarget(PointCloud({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}));
  icp.setInputSource(PointCloud({{10, 0, 0}, {0, 10, 0}, {0.1f, 0, 0}, {20, 20, 20}}));
  const Eigen::Matrix4f guess = rigidMotion(0, 0, 0, {0.01, 0, 0});
  icp.setTransformationMatrix(guess);
  EXPECT_EQ(icp.align(), guess);
  EXPECT_FALSE(icp.hasConverged());
  EXPECT_EQ(icp.getStopReason(), StopReason::NotEnoughCorrespondences);
  EXPECT_EQ(icp.getIterations(), 0);
}

TEST_P(Icp, EmptyAndAllNanCloudsAreClearErrors) {
  IterativeClosestPoint icp = make();
  EXPECT_THROW(icp.align(), std::invalid_argument);  // nothing set
  const float nan = std::numeric_limits<float>::quiet_NaN();
  icp.setInputTarget(PointCloud({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  icp.setInputSource(PointCloud({{nan, 0, 0}, {0, nan, 0}}));
  try {
    icp.align();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("source cloud has no finite points"), std::string::npos) << e.what();
  }
  icp.setInputSource(PointCloud({{0, 0, 0}}));
  icp.setInputTarget(PointCloud());
  EXPECT_THROW(icp.align(), std::invalid_argument);
}

TEST_P(Icp, NonFinitePointsAreSkippedAndCounted) {
  const PointCloud target = sampleStreetScene(20000, 4, 1, 0.0f);
  PointCloud src = randomSample(target, 1000, 3);
  PointCloud dirty = src;
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  dirty.push_back(nan, 1, 2);
  dirty.push_back(0, inf, 2);
  PointCloud dirty_target = target;
  dirty_target.push_back(nan, nan, nan);
  IterativeClosestPoint a = make(), b = make();
  for (auto* icp : {&a, &b}) paperSettings(*icp);
  a.setInputSource(src);
  a.setInputTarget(target);
  b.setInputSource(dirty);
  b.setInputTarget(dirty_target);
  EXPECT_EQ(a.align(), b.align());
  EXPECT_EQ(b.getSkippedSourcePoints(), 2u);
  EXPECT_EQ(b.getSkippedTargetPoints(), 1u);
  EXPECT_EQ(a.getFitnessScore(), b.getFitnessScore());
}

TEST_P(Icp, FitnessScoreIsPclsMeanSquaredDistanceWithSquaredMaxRange) {
  // Source 0.5 m above a dense plane: every squared distance is 0.25.
  std::vector<Eigen::Vector3f> plane, above;
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) plane.emplace_back(0.1f * i, 0.1f * j, 0.0f);
  for (int i = 5; i < 45; i += 4)
    for (int j = 5; j < 45; j += 4) above.emplace_back(0.1f * i, 0.1f * j, 0.5f);
  IterativeClosestPoint icp = make();
  icp.setInputTarget(plane);
  icp.setInputSource(above);
  icp.setMaximumIterations(1);
  icp.setMaxCorrespondenceDistance(0.1);  // no correspondences: T stays identity
  icp.align();
  EXPECT_NEAR(icp.getFitnessScore(), 0.25, 1e-6);
  EXPECT_NEAR(icp.getFitnessScore(0.3), 0.25, 1e-6);  // 0.25 <= 0.3: max_range compares d^2
  EXPECT_EQ(icp.getFitnessScore(0.2), std::numeric_limits<double>::max());
}

TEST_P(Icp, RepeatedAlignGivesIdenticalResults) {
  // PCL keeps the previous MSE between align() calls; fpps resets it, so a
  // second align() is the same computation as the first.
  const PointCloud target = sampleStreetScene(20000, 5, 1);
  const PointCloud src = transformed(sampleStreetScene(2000, 5, 2), rigidMotion(0.01, 0, 0, {0.2, 0, 0}));
  IterativeClosestPoint icp = make();
  paperSettings(icp);
  icp.setInputSource(src);
  icp.setInputTarget(target);
  const Eigen::Matrix4f first = icp.align();
  const int iterations = icp.getIterations();
  EXPECT_EQ(icp.align(), first);
  EXPECT_EQ(icp.getIterations(), iterations);
}

TEST_P(Icp, AcceptsVectorsAndFloatBuffers) {
  const std::vector<float> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0, 1, 0, 1};
  std::vector<float> xyzi;
  for (std::size_t i = 0; i < xyz.size(); i += 3) xyzi.insert(xyzi.end(), {xyz[i], xyz[i + 1], xyz[i + 2], 0.5f});
  IterativeClosestPoint icp = make();
  icp.setInputTarget(xyz.data(), 6, 3);
  icp.setInputSource(xyzi.data(), 6, 4);
  EXPECT_TRUE(icp.align().isIdentity(1e-6));
  EXPECT_TRUE(icp.hasConverged());
}

TEST_P(Icp, InvalidParametersAreRejected) {
  IterativeClosestPoint icp = make();
  EXPECT_THROW(icp.setMaxCorrespondenceDistance(0), std::invalid_argument);
  EXPECT_THROW(icp.setMaxCorrespondenceDistance(-1), std::invalid_argument);
  EXPECT_THROW(icp.setMaxCorrespondenceDistance(std::nan("")), std::invalid_argument);
  EXPECT_THROW(icp.setMaxIterationCount(0), std::invalid_argument);
  EXPECT_THROW(icp.setTransformationEpsilon(-1), std::invalid_argument);
  EXPECT_THROW(icp.setTransformationRotationEpsilon(2), std::invalid_argument);
  Eigen::Matrix4f bad = Eigen::Matrix4f::Identity();
  bad(0, 3) = std::numeric_limits<float>::quiet_NaN();
  icp.setTransformationMatrix(bad);
  icp.setInputSource(PointCloud({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  icp.setInputTarget(PointCloud({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  EXPECT_THROW(icp.align(), std::invalid_argument);
}

TEST_P(Icp, CollinearCloudsAreReportedDegenerate) {
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 100; ++i) line.emplace_back(0.1f * i, 0, 0);
  IterativeClosestPoint icp = make();
  icp.setInputTarget(line);
  icp.setInputSource(line);
  icp.align();
  EXPECT_EQ(icp.getStopReason(), StopReason::Degenerate);
  EXPECT_FALSE(icp.hasConverged());
}

TEST_P(Icp, AlignsARealKittiPairCloseToGroundTruth) {
  const std::string dir = test::dataDir() + "/kitti/sequences/07";
  FPPS_REQUIRE_FILE(test::kittiScan("07", 1));
  const Sequence seq = readSequence(dir);
  ASSERT_TRUE(seq.ground_truth) << seq.ground_truth_warning;
  IterativeClosestPoint icp = make();
  paperSettings(icp);
  icp.setInputTarget(readCloud(seq.scans[0]));
  icp.setInputSource(randomSample(readCloud(seq.scans[1]), 4096, 1));
  const Eigen::Matrix4d T = icp.align().cast<double>();
  EXPECT_TRUE(icp.hasConverged());
  // The true step is 9.2 cm (poses/07.txt through calib.txt's Tr); the
  // paper's point-to-point ICP measures 3.8 cm from it, identity would be 9.2.
  const Pose truth = seq.groundTruthMotion(0, 1), err = truth.inverse() * T;
  const double step = truth.block(0, 3, 3, 1).norm(), off = err.block(0, 3, 3, 1).norm();
  EXPECT_GT(step, 0.09);
  EXPECT_LT(off, 0.5 * step) << "translation error " << off << " m of a " << step << " m step";
  EXPECT_LT(Eigen::AngleAxisd(err.topLeftCorner<3, 3>()).angle() * 180 / M_PI, 0.1);
  EXPECT_LT(std::sqrt(icp.getFitnessScore(1.0)), 0.3);
}

TEST_P(Icp, AlignsThePclBunnyPair) {
  const std::string a = test::dataDir() + "/pcl/bun0.pcd", b = test::dataDir() + "/pcl/bun4.pcd";
  FPPS_REQUIRE_FILE(a);
  IterativeClosestPoint icp = make();
  icp.setInputTarget(readCloud(a));
  icp.setInputSource(readCloud(b));
  icp.setMaximumIterations(50);
  icp.setTransformationEpsilon(1e-8);
  icp.align();
  EXPECT_TRUE(icp.hasConverged());
  EXPECT_LT(icp.getFitnessScore(), 1e-4);
}

// Anderson acceleration (off by default: PCL's iterations) reaches the same
// motion as plain ICP on a KITTI pair where plain ICP crawls (seq 00, ~30
// iterations), in under 60 % of the iterations, with every backend; the
// history is checked.
TEST_P(Icp, AndersonAccelerationReachesTheSameMotionInFewerIterations) {
  FPPS_REQUIRE_FILE(test::kittiScan("00", 1));
  const PointCloud target = readCloud(test::kittiScan("00", 0));
  const PointCloud source = randomSample(readCloud(test::kittiScan("00", 1)), 4096, 1);
  Eigen::Matrix4f T[2];
  int iterations[2];
  double fitness[2];
  for (int k = 0; k < 2; ++k) {
    IterativeClosestPoint icp = make();
    paperSettings(icp);
    EXPECT_EQ(icp.getAndersonAcceleration(), 0);
    icp.setAndersonAcceleration(k ? 5 : 0);
    icp.setInputSource(source);
    icp.setInputTarget(target);
    T[k] = icp.align();
    EXPECT_TRUE(icp.hasConverged()) << k;
    iterations[k] = icp.getIterations();
    fitness[k] = icp.getFitnessScore(1.0);
  }
  EXPECT_LT(5 * iterations[1], 3 * iterations[0]) << iterations[1] << " accelerated, " << iterations[0] << " plain";
  EXPECT_LT(translationError(T[1], T[0]), 0.01);
  EXPECT_LT(rotationErrorDeg(T[1], T[0]), 0.05);
  EXPECT_LT(fitness[1], 1.01 * fitness[0]);
  IterativeClosestPoint icp = make();
  EXPECT_THROW(icp.setAndersonAcceleration(-1), std::invalid_argument);
  EXPECT_THROW(icp.setAndersonAcceleration(17), std::invalid_argument);
}

// The profile adds up: its phases are the preparation getLastPreparationMs
// reports, its iterations the align's, and the cpu backend counts each
// query once (by its cache, or by a search and/or a collection); an align
// with nothing new prepares nothing.
TEST_P(Icp, TheProfileAccountsForEveryIterationAndQuery) {
  const PointCloud target = sampleStreetScene(20000, 4, 1, 0.0f);
  const Eigen::Matrix4f truth = rigidMotion(0.01, 0.002, 0, {0.2, -0.1, 0.0});
  const PointCloud source = transformed(randomSample(target, 2000, 3), Eigen::Matrix4f(truth.inverse()));
  IterativeClosestPoint icp = make();
  paperSettings(icp);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.align();
  const AlignProfile p = icp.getLastProfile();
  EXPECT_EQ(p.iterations, icp.getIterations());
  EXPECT_GT(p.iterations, 2);
  EXPECT_EQ(p.preparationMs(), icp.getLastPreparationMs());
  EXPECT_GT(p.target_ms, 0.0);
  EXPECT_GT(p.search_ms, 0.0);
  EXPECT_GE(p.solve_ms, 0.0);
  if (GetParam() == "cpu") {
    EXPECT_EQ(p.counts.queries, std::uint64_t(p.iterations) * source.size());
    EXPECT_GE(p.counts.searched, source.size());  // the first iteration has no caches
    EXPECT_GT(p.counts.by_cache, 0u);
    EXPECT_GT(p.counts.collected, 0u);
    EXPECT_LE(p.counts.by_cache + std::max(p.counts.searched, p.counts.collected), p.counts.queries);
    EXPECT_GE(p.counts.by_cache + p.counts.searched + p.counts.collected, p.counts.queries);
    EXPECT_GT(p.counts.candidates, p.counts.searched);
  }
  icp.align();  // nothing changed: nothing to prepare, and the counts are this align's alone
  EXPECT_EQ(icp.getLastProfile().target_ms + icp.getLastProfile().source_ms, 0.0);
  if (GetParam() == "cpu") {
    EXPECT_EQ(icp.getLastProfile().counts.queries, std::uint64_t(p.iterations) * source.size());
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Icp, ::testing::ValuesIn(test::runnableBackends()),
                         [](const auto& info) { return info.param; });

TEST(Backends, UnknownNamesListTheAvailableOnes) {
  try {
    makeBackend("cuda");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("available: flann"), std::string::npos) << e.what();
  }
  setenv("FPPS_BACKEND", "nonexistent", 1);
  EXPECT_THROW(IterativeClosestPoint{}, std::invalid_argument);
  unsetenv("FPPS_BACKEND");
  EXPECT_EQ(IterativeClosestPoint().backend().name(), "cpu") << "the default: the exact grid";
}

// One check of the named options, whatever the backend: each bad value is
// refused with its choices.
TEST(Backends, UnknownOptionChoicesAreNamedOnEveryBackend) {
  const auto message = [](const std::string& backend, const BackendOptions& o) {
    try {
      makeBackend(backend, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  for (const std::string& backend : test::runnableBackends()) {
    BackendOptions search, variant, fused;
    search.search = "kd";
    variant.variant = "systolic";
    fused.fused_plane = "yes";
    EXPECT_NE(message(backend, search).find("unknown search 'kd' (grid or brute"), std::string::npos) << backend;
    EXPECT_NE(message(backend, variant).find("variant 'systolic' (ndrange or task"), std::string::npos) << backend;
    EXPECT_NE(message(backend, fused).find("setting 'yes' (on or off"), std::string::npos) << backend;
    BackendOptions good;
    good.search = searchChoices().back();
    good.variant = variantChoices().front();
    EXPECT_EQ(message(backend, good), "accepted") << backend;
  }
}

TEST(Backends, FloatThresholdMatchesPclsDoubleComparison) {
  EXPECT_LE(double(floatThreshold(0.1)), 0.1);
  EXPECT_GT(double(std::nextafter(floatThreshold(0.1), 1.0f)), 0.1);
  EXPECT_EQ(floatThreshold(1.0), 1.0f);
  EXPECT_EQ(floatThreshold(1.7976931348623157e308), std::numeric_limits<float>::infinity());
}

}  // namespace
}  // namespace fpps
