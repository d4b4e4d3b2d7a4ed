#include "fpps/estimation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "fpps/synthetic.h"

namespace fpps {
namespace {

Moments momentsOfPairs(const std::vector<Eigen::Vector3f>& src, const Eigen::Matrix4f& T,
                       const Eigen::Vector3f& offset) {
  Moments m;
  for (const auto& p : src) {
    const Eigen::Vector3f s = p + offset;
    const Eigen::Vector3f t = (T * s.homogeneous()).head<3>();
    m.add(s.data(), t.data(), (t - s).squaredNorm());
  }
  return m;
}

std::vector<Eigen::Vector3f> randomPoints(int n, float extent, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

TEST(Estimation, RecoversAKnownRigidMotionExactly) {
  const Eigen::Matrix4f T = rigidMotion(0.3, -0.1, 0.05, {1.0, -2.0, 0.5});
  const RigidEstimate e = estimateRigidTransform(momentsOfPairs(randomPoints(500, 20, 1), T, {0, 0, 0}));
  EXPECT_FALSE(e.degenerate);
  EXPECT_TRUE(e.transform.isApprox(T.cast<double>(), 1e-6)) << e.transform;
}

TEST(Estimation, KeepsPrecisionFarFromTheOrigin) {
  // Points 80 m out, as at the edge of a KITTI scan, plus a 1 km offset.
  const Eigen::Matrix4f T = rigidMotion(0.01, 0.0, 0.0, {0.5, 0.1, 0.0});
  const RigidEstimate e = estimateRigidTransform(momentsOfPairs(randomPoints(4096, 80, 2), T, {1000, 0, 0}));
  const Eigen::Matrix4d diff = e.transform - T.cast<double>();
  EXPECT_NEAR(diff.block(0, 3, 3, 1).norm(), 0.0, 2e-3);
  EXPECT_NEAR(diff.block(0, 0, 3, 3).norm(), 0.0, 2e-6);
}

TEST(Estimation, NeverReturnsAReflection) {
  Moments m;
  // Target is the source mirrored in x: the best proper rotation, not a mirror.
  for (const auto& p : randomPoints(100, 5, 3)) {
    const Eigen::Vector3f t(-p.x(), p.y(), p.z());
    m.add(p.data(), t.data(), (t - p).squaredNorm());
  }
  const RigidEstimate e = estimateRigidTransform(m);
  EXPECT_NEAR(e.transform.block(0, 0, 3, 3).determinant(), 1.0, 1e-9);
}

TEST(Estimation, FlagsCollinearAndCoincidentCorrespondences) {
  Moments line, point;
  for (int i = 0; i < 10; ++i) {
    const float s[3] = {float(i), 0, 0}, t[3] = {float(i) + 0.1f, 0, 0}, c[3] = {1, 2, 3};
    line.add(s, t, 0.01);
    point.add(c, c, 0);
  }
  EXPECT_TRUE(estimateRigidTransform(line).degenerate);
  EXPECT_TRUE(estimateRigidTransform(point).degenerate);
  EXPECT_THROW(estimateRigidTransform(Moments{}), std::invalid_argument);
}

}  // namespace
}  // namespace fpps
