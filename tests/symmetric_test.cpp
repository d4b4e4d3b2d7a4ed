// Symmetric point-to-plane ICP (Rusinkiewicz 2019) as a cost object: it
// converges in fewer iterations than point-to-plane to a fit as close, and
// gives the same bits on every backend and thread count.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstring>
#include <iostream>

#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

const Eigen::Matrix4f kMotion = rigidMotion(0.01, -0.01, 0.1, {0.6, -0.3, 0.05});  // target <- source

struct Fit {
  Eigen::Matrix4f T;
  int iterations;
  bool converged;
};

Fit align(Method method, const PointCloud& source, const PointCloud& target, const std::string& backend = "cpu",
          int threads = 0) {
  BackendOptions options;
  options.threads = threads;
  IterativeClosestPoint icp = test::paperIcp(backend, method, options);
  NormalOptions n;
  n.threads = threads;
  icp.setNormalOptions(n);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  const Eigen::Matrix4f T = icp.align();
  return {T, icp.getIterations(), icp.hasConverged()};
}

double translationError(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) {
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}
double rotationErrorDeg(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) {
  const Eigen::Matrix3d d = (a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>()).cast<double>();
  return Eigen::AngleAxisd(d).angle() * 180 / M_PI;
}

// A street seen twice: another draw of its points from the moved frame.
struct Pair {
  PointCloud source, target;
};
Pair streetPair() {
  return {transformed(sampleStreetScene(20000, 3, 9), kMotion.inverse()), sampleStreetScene(60000, 3, 4)};
}

// Fewer iterations (or, `or_as_many`, no more) to a fit as close to the truth.
void expectFasterAtNoWorseFit(const Pair& p, const Eigen::Matrix4f& truth, const std::string& what, bool or_as_many) {
  const Fit plane = align(Method::PointToPlane, p.source, p.target);
  const Fit symmetric = align(Method::Symmetric, p.source, p.target);
  std::cout << "[symmetric] " << what << ": point-to-plane " << plane.iterations << " iterations, |dt| "
            << translationError(plane.T, truth) << " m, " << rotationErrorDeg(plane.T, truth) << " deg; symmetric "
            << symmetric.iterations << " iterations, |dt| " << translationError(symmetric.T, truth) << " m, "
            << rotationErrorDeg(symmetric.T, truth) << " deg\n";
  EXPECT_TRUE(symmetric.converged);
  EXPECT_LE(symmetric.iterations, plane.iterations - (or_as_many ? 0 : 1));
  EXPECT_LE(translationError(symmetric.T, truth), std::max(translationError(plane.T, truth), 1e-6));
  EXPECT_LE(rotationErrorDeg(symmetric.T, truth), std::max(rotationErrorDeg(plane.T, truth), 1e-5));
}

TEST(Symmetric, ConvergesOnAStreetInFewerIterationsThanPointToPlaneAtNoWorseFit) {
  expectFasterAtNoWorseFit(streetPair(), kMotion, "street", false);
}

// A real scan's own normals, sampled: no gain in iterations, none lost.
TEST(Symmetric, ConvergesOnAKittiScanInNoMoreIterationsThanPointToPlaneAtNoWorseFit) {
  FPPS_REQUIRE_FILE(test::kittiScan("07", 1));
  const PointCloud target = readCloud(test::kittiScan("07", 0));
  // The scan against itself moved: the truth is known to the bit.
  const Pair p{randomSample(transformed(target, kMotion.inverse()), kPaperSample, 1), target};
  expectFasterAtNoWorseFit(p, kMotion, "KITTI 07 frame 0, moved", true);
}

TEST(Symmetric, EveryBackendAndThreadCountGivesTheSameBits) {
  const Pair p = streetPair();
  const Fit reference = align(Method::Symmetric, p.source, p.target, "cpu", 1);
  EXPECT_GT(reference.iterations, 1);
  for (const std::string& backend : test::runnableBackends())
    for (int threads : {1, 2}) {
      const Fit r = align(Method::Symmetric, p.source, p.target, backend, threads);
      EXPECT_EQ(std::memcmp(r.T.data(), reference.T.data(), sizeof(float) * 16), 0)
          << backend << " with " << threads << " threads:\n"
          << r.T << "\nagainst\n"
          << reference.T;
      EXPECT_EQ(r.iterations, reference.iterations) << backend;
    }
}

}  // namespace
}  // namespace fpps
