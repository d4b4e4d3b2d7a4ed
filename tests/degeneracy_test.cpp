// Degenerate correspondences, on every backend and for both methods: a source
// that cannot determine a rigid motion must stop with StopReason::Degenerate,
// not "converge" to an arbitrary rotation. Point-to-point loses the rotation
// when its correspondences have rank < 2 (a point, a line); point-to-plane
// also loses it on one plane (sliding along the plane is unobservable).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <tuple>

#include "fpps/estimation.h"
#include "fpps/fixed_point_moments.h"
#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/plane_system.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

// Every cloud is seen in a frame tilted off the axes, so that no coordinate
// or normal is exact and float noise reaches every sum.
const Eigen::Matrix4f kTilt = rigidMotion(0.3, 0.2, 0.1, {3, -2, 0.5});
PointCloud tilted(const PointCloud& c) {
  return transformed(c, kTilt);
}

// A room's corner, its floor at z = -1.7 and walls at x = 30, y = 30; the
// clouds below lie away from the walls and from the target's centre (where
// the sums' origin is).
PointCloud roomCorner() {
  PointCloud c;
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 120; ++j) c.push_back(0.25f * float(i), 0.25f * float(j), -1.7f);
  for (int i = 0; i < 120; ++i)
    for (int k = 0; k < 12; ++k) {
      c.push_back(30.0f, 0.25f * float(i), -1.7f + 0.25f * float(k + 1));
      c.push_back(0.25f * float(i), 30.0f, -1.7f + 0.25f * float(k + 1));
    }
  return tilted(c);
}

using Case = std::tuple<std::string, Method>;
class Degeneracy : public ::testing::TestWithParam<Case> {
 protected:
  IterativeClosestPoint make() const {
    IterativeClosestPoint icp(std::get<0>(GetParam()));
    icp.setMethod(std::get<1>(GetParam()));
    icp.setMaximumIterations(50);
    icp.setMaxCorrespondenceDistance(1.0);
    icp.setTransformationEpsilon(1e-5);
    return icp;
  }
  bool pointToPlane() const { return std::get<1>(GetParam()) == Method::PointToPlane; }

  void expectDegenerate(const PointCloud& source, const PointCloud& target) const {
    IterativeClosestPoint icp = make();
    icp.setInputSource(tilted(source));
    icp.setInputTarget(target);
    const Eigen::Matrix4f T = icp.align();
    EXPECT_EQ(icp.getStopReason(), StopReason::Degenerate) << toString(icp.getStopReason());
    EXPECT_FALSE(icp.hasConverged());
    EXPECT_EQ(icp.getIterations(), 0) << "the first step is already undetermined";
    EXPECT_EQ(T, Eigen::Matrix4f::Identity()) << "the guess comes back, not an arbitrary rotation";
  }
};

TEST_P(Degeneracy, OnePointRepeatedIsRankZero) {
  // Far from the target's centre, so the float sums do not cancel exactly.
  expectDegenerate(PointCloud(std::vector<Eigen::Vector3f>(3000, Eigen::Vector3f(28.3f, 27.1f, -1.68f))), roomCorner());
}

TEST_P(Degeneracy, CollinearPointsAreRankOne) {
  // A line across the floor, along no axis: its coordinates are not exact.
  PointCloud line;
  for (int i = 0; i < 200; ++i) line.push_back(5 + 0.06f * float(i), 5 + 0.08f * float(i), -1.69f);
  expectDegenerate(line, roomCorner());
}

TEST_P(Degeneracy, APlaneIsDegenerateForPointToPlaneOnly) {
  PointCloud patch;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) patch.push_back(8.03f + 0.3f * float(i), 6.02f + 0.3f * float(j), -1.68f);
  if (pointToPlane()) return expectDegenerate(patch, roomCorner());
  // Point-to-point: a planar cross-covariance (rank 2) still fixes the rotation.
  IterativeClosestPoint icp = make();
  icp.setInputSource(tilted(patch));
  icp.setInputTarget(roomCorner());
  const Eigen::Matrix4f T = icp.align();
  EXPECT_TRUE(icp.hasConverged()) << toString(icp.getStopReason());
  EXPECT_GT(icp.getIterations(), 0);
  EXPECT_NEAR((T.topLeftCorner<3, 3>().determinant()), 1.0f, 1e-4f);
  const PointCloud moved = transformed(tilted(patch), kTilt.inverse() * T);  // back in the room's frame
  for (std::size_t i = 0; i < moved.size(); ++i)
    ASSERT_NEAR(moved.point(i).z(), -1.7f, 2e-3f) << "lowered onto the floor: point " << i;
}

TEST_P(Degeneracy, RepeatedPointAgainstARealKittiScan) {
  const std::string f = test::kittiScan("07", 0);
  FPPS_REQUIRE_FILE(f);
  IterativeClosestPoint icp = make();
  icp.setInputSource(std::vector<Eigen::Vector3f>(3000, Eigen::Vector3f(5.3f, 2.1f, -1.2f)));
  icp.setInputTarget(readCloud(f));
  EXPECT_EQ(icp.align(), Eigen::Matrix4f::Identity());
  EXPECT_EQ(icp.getStopReason(), StopReason::Degenerate) << toString(icp.getStopReason());
}

// A corridor: two walls 3 m apart and the floor between them, 39 m long.
// Sliding along it moves no point off its plane. (Its 0.3 m spacing keeps
// neighbours off the normals' 0.5 m radius: a neighbour on the boundary,
// in on one side and out on the other after rounding, would tilt the
// normals where floor meets wall along the corridor.)
PointCloud corridor() {
  PointCloud c;
  for (int i = 0; i < 130; ++i) {
    const float y = 0.3f * float(i);
    for (int k = 0; k < 10; ++k) {
      c.push_back(0.0f, y, -1.7f + 0.3f * float(k + 1));
      c.push_back(3.0f, y, -1.7f + 0.3f * float(k + 1));
    }
    for (int j = 0; j <= 10; ++j) c.push_back(0.3f * float(j), y, -1.7f);
  }
  return c;
}

TEST_P(Degeneracy, ACorridorIsDegenerateForPointToPlaneOnly) {
  PointCloud middle;  // 20 m of it, away from its ends
  const PointCloud all = corridor();
  for (std::size_t i = 0; i < all.size(); ++i)
    if (all.point(i).y() > 10 && all.point(i).y() < 30) middle.push_back(all.point(i));
  if (pointToPlane()) return expectDegenerate(middle, tilted(all));
  IterativeClosestPoint icp = make();  // point-to-point: three spread axes fix every motion
  icp.setInputSource(tilted(middle));
  icp.setInputTarget(tilted(all));
  const Eigen::Matrix4f T = icp.align();
  EXPECT_TRUE(icp.hasConverged()) << toString(icp.getStopReason());
  EXPECT_LT((T - Eigen::Matrix4f::Identity()).cwiseAbs().maxCoeff(), 1e-4f);
}

// The room's far corner only: two rows of floor, its wall and a 0.5 m strip of
// the other wall. Thin, but every motion moves some point off its plane: a
// rank test that fires too eagerly calls it degenerate.
TEST_P(Degeneracy, AThinButCompleteCornerIsSolved) {
  const PointCloud room = transformed(roomCorner(), kTilt.inverse());
  PointCloud strip;
  for (std::size_t i = 0; i < room.size(); ++i)
    if (room.point(i).y() > 29.4f) strip.push_back(room.point(i));
  const Eigen::Matrix4f motion =
      rigidMotion(0.001, -0.0008, 0.0012, {0.03, -0.02, 0.015});  // < 0.1 m anywhere: half the spacing
  IterativeClosestPoint icp = make();
  icp.setInputSource(tilted(transformed(strip, motion.inverse())));
  icp.setInputTarget(roomCorner());
  const Eigen::Matrix4f T = icp.align();
  EXPECT_TRUE(icp.hasConverged()) << toString(icp.getStopReason());
  const Eigen::Matrix4f truth = kTilt * motion * kTilt.inverse();
  EXPECT_LT((T - truth).cwiseAbs().maxCoeff(), 2e-3f) << T << "\n" << truth;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Degeneracy,
                         ::testing::Combine(::testing::ValuesIn(test::runnableBackends()),
                                            ::testing::Values(Method::PointToPoint, Method::PointToPlane)),
                         [](const auto& info) {
                           return std::get<0>(info.param) +
                                  (std::get<1>(info.param) == Method::PointToPlane ? "_PointToPlane" : "_PointToPoint");
                         });

// The rank test's threshold follows the clouds' scale: the sums' float noise
// grows with the distance from their origin, and a genuine cloud of any size
// stays non-degenerate.
Moments fixedPointMoments(const std::vector<Eigen::Vector3f>& s, const std::vector<Eigen::Vector3f>& t,
                          const Eigen::Vector3f& origin, double radius) {
  const FixedPointScales k = FixedPointScales::choose(origin, radius, 1.0, s.size());
  FixedPointSums sums{};
  for (std::size_t i = 0; i < s.size(); ++i)
    addFixedPoint(sums, k, s[i].data(), t[i].data(), (t[i] - s[i]).squaredNorm());
  return toMoments(sums, k);
}

TEST(RankTest, ThresholdFollowsTheScale) {
  for (const float scale : {1e-3f, 1.0f, 1e3f}) {
    const Eigen::Vector3f at = scale * Eigen::Vector3f(0.7f, -0.4f, 0.3f),
                          step = 1e-3f * scale * Eigen::Vector3f(1, 2, 0.5f);
    std::vector<Eigen::Vector3f> point(500, at), line, cloud;
    for (int i = 0; i < 500; ++i) line.push_back(at + float(i) * step);
    const PointCloud random = test::randomCloud(500, 0.1f * scale, 7);
    for (std::size_t i = 0; i < random.size(); ++i) cloud.push_back(at + random.point(i));
    std::vector<Eigen::Vector3f> shifted = cloud;
    for (auto& p : shifted) p += 1e-3f * scale * Eigen::Vector3f(1, 0, 0);
    EXPECT_TRUE(estimateRigidTransform(fixedPointMoments(point, point, Eigen::Vector3f::Zero(), 3 * scale)).degenerate)
        << "scale " << scale;
    EXPECT_TRUE(estimateRigidTransform(fixedPointMoments(line, line, Eigen::Vector3f::Zero(), 3 * scale)).degenerate)
        << "scale " << scale;
    const RigidEstimate e =
        estimateRigidTransform(fixedPointMoments(cloud, shifted, Eigen::Vector3f::Zero(), 3 * scale));
    EXPECT_FALSE(e.degenerate) << "scale " << scale;
    EXPECT_NEAR(e.transform(0, 3), 1e-3 * scale, 1e-5 * scale);
  }
}

// Point-to-plane's rank test is scale-free: at a millimetre, a metre or a
// kilometre a plane and a corridor are rank deficient and a corner is not.
PlaneSystem planeSystem(const PointCloud& points, const std::vector<Eigen::Vector3f>& normals, float scale,
                        const Eigen::Vector3f& shift) {
  const PlaneScales k = PlaneScales::choose(60.0 * scale, 4.0 * (scale * shift).squaredNorm(), points.size());
  PlaneSums sums{};
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f s = scale * points.point(i), t = s + scale * shift;
    addPlane(sums, k, s.data(), t.data(), normals[i].data(), (t - s).squaredNorm());
  }
  return toPlaneSystem(sums, k);
}

TEST(RankTest, PointToPlaneThresholdFollowsTheScale) {
  const PointCloud room = roomCorner(), hall = tilted(corridor());
  const Eigen::Matrix3f R = kTilt.topLeftCorner<3, 3>();
  auto normalsOf = [&](const PointCloud& c, bool is_hall) {
    std::vector<Eigen::Vector3f> n;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3f p =
          transformed(PointCloud(std::vector<Eigen::Vector3f>{c.point(i)}), kTilt.inverse()).point(0);
      const bool floor = std::abs(p.z() + 1.7f) < 1e-3f;
      const bool x_wall =
          is_hall ? (std::abs(p.x()) < 1e-3f || std::abs(p.x() - 3) < 1e-3f) : std::abs(p.x() - 30) < 1e-3f;
      n.push_back(R * (floor    ? Eigen::Vector3f::UnitZ()
                       : x_wall ? Eigen::Vector3f::UnitX()
                                : Eigen::Vector3f::UnitY()));
    }
    return n;
  };
  const auto room_normals = normalsOf(room, false), hall_normals = normalsOf(hall, true);
  PointCloud floor;
  std::vector<Eigen::Vector3f> floor_normals;
  for (std::size_t i = 0; i < room.size(); ++i)
    if (room_normals[i].isApprox(R * Eigen::Vector3f::UnitZ())) {
      floor.push_back(room.point(i));
      floor_normals.push_back(room_normals[i]);
    }
  const Eigen::Vector3f shift(0.01f, -0.02f, 0.005f);
  for (const float scale : {1e-3f, 1.0f, 1e3f}) {
    EXPECT_TRUE(solvePointToPlane(planeSystem(floor, floor_normals, scale, shift)).degenerate) << scale;
    EXPECT_TRUE(solvePointToPlane(planeSystem(hall, hall_normals, scale, shift)).degenerate) << scale;
    const PlaneEstimate e = solvePointToPlane(planeSystem(room, room_normals, scale, shift));
    EXPECT_FALSE(e.degenerate) << scale;
    const double moved = e.transform.block<3, 1>(0, 3).norm();
    EXPECT_NEAR(moved, scale * shift.norm(), 1e-3 * scale * shift.norm()) << scale;
  }
}

}  // namespace
}  // namespace fpps
