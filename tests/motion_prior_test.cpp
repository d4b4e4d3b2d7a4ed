// Motion priors: a sensor swung left and right in turn defeats constant
// velocity; the true motion, a few degrees and centimetres off, brings the
// odometry back onto the path. Priors from KITTI and TUM files.
#include "fpps/motion_prior.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>

#include "fpps/evaluation.h"
#include "fpps/io.h"
#include "fpps/odometry.h"
#include "fpps/synthetic.h"
#include "fpps/synthetic_lidar.h"

namespace fpps {
namespace {

SyntheticSequence swungSequence() {
  SyntheticLidarOptions o;
  o.frames = 8;
  o.seed = 4;
  o.heading_swing_deg = 10;  // +-20 degrees a frame, in turn
  return simulateLidarSequence(o);
}

// The odometry's worst per-frame error against the simulation's motion, or
// infinity when it lost track.
double worstStepError(const SyntheticSequence& s, const std::vector<std::optional<Pose>>& priors,
                      double* worst_deg = nullptr) {
  IterativeClosestPoint icp("cpu");
  icp.setMethod(Method::PointToPlane);
  icp.setMaximumIterations(50);
  Odometry odometry(icp);
  try {
    for (std::size_t i = 0; i < s.scans.size(); ++i) odometry.registerFrame(s.scans[i], {}, priors[i]);
  } catch (const std::runtime_error&) {
    return std::numeric_limits<double>::infinity();
  }
  double worst = 0, deg = 0;
  for (const FrameError& e : relativePoseErrors(odometry.poses(), s.velodyne_poses)) {
    worst = std::max(worst, e.translation_m);
    deg = std::max(deg, e.rotation_deg);
  }
  if (worst_deg) *worst_deg = deg;
  return worst;
}

Pose perturbed(const Pose& motion, std::mt19937& rng) {
  std::uniform_real_distribution<double> sign(-1, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d(sign(rng), sign(rng), sign(rng)).normalized();
  Pose off = Pose::Identity();
  off.topLeftCorner<3, 3>() = Eigen::AngleAxisd(2.0 * M_PI / 180, axis).toRotationMatrix();
  off.topRightCorner<3, 1>() = 0.05 * Eigen::Vector3d(sign(rng), sign(rng), sign(rng)).normalized();
  return motion * off;
}

TEST(MotionPrior, BringsASwungSensorBackWhereConstantVelocityFails) {
  const SyntheticSequence s = swungSequence();
  std::vector<std::optional<Pose>> none(s.scans.size()), priors(s.scans.size());
  std::mt19937 rng(7);
  for (std::size_t i = 1; i < s.scans.size(); ++i)
    priors[i] = perturbed(Pose(s.velodyne_poses[i - 1].inverse() * s.velodyne_poses[i]), rng);
  const double constant_velocity = worstStepError(s, none);
  double degrees = 0;
  const double with_prior = worstStepError(s, priors, &degrees);
  EXPECT_GT(constant_velocity, 0.5);  // lost, or metres off
  // The odometry's own accuracy on these scans: 0.16 m and 0.43 degrees at worst given the exact motion.
  EXPECT_LT(with_prior, 0.2);
  EXPECT_LT(degrees, 0.6);
}

TEST(MotionPrior, KittiPosesByFrameAndTumPosesByTime) {
  const Eigen::Matrix4d Tr = syntheticVeloToCam();
  Trajectory velodyne;
  for (int i = 0; i < 4; ++i) velodyne.push_back(rigidMotion(0.1 * i, 0, 0, {double(i), 0.5 * i, 0}).cast<double>());
  Trajectory cam;
  for (const Pose& V : velodyne) cam.push_back(Tr * V * Tr.inverse());
  const std::string kitti = ::testing::TempDir() + "fpps_prior.txt", tum = ::testing::TempDir() + "fpps_prior.tum";
  writeKittiPoses(kitti, cam);
  writeTumPoses(tum, cam, {10.0, 10.1, 10.2, 10.3});
  const Pose truth = velodyne[1].inverse() * velodyne[2];
  const MotionPrior by_frame = MotionPrior::read(kitti, Tr), by_time = MotionPrior::read(tum, Tr);
  EXPECT_FALSE(by_frame.timestamped());
  EXPECT_TRUE(by_time.timestamped());
  EXPECT_LT((by_frame.motion(2, std::nullopt, std::nullopt) - truth).norm(), 1e-6);
  EXPECT_LT((by_time.motion(2, 10.1, 10.2) - truth).norm(), 1e-6);
  // Halfway between poses: half the step (the motion is a rotation about z and a translation).
  const Pose half = by_time.motion(1, 10.0, 10.05);
  EXPECT_NEAR(half(0, 3), 0.5, 1e-3);  // interpolated in the camera frame: not exactly the half
  EXPECT_NEAR(std::atan2(half(1, 0), half(0, 0)), 0.05, 1e-6);
  EXPECT_THROW(by_frame.motion(4, std::nullopt, std::nullopt), IoError);  // no pose for frame 4
  EXPECT_THROW(by_time.motion(1, 10.0, 10.4), IoError);                   // past the poses' times
  EXPECT_THROW(by_time.motion(1, std::nullopt, std::nullopt), IoError);   // frames without times
  std::ofstream(kitti) << "1 2 3\n";
  EXPECT_THROW(MotionPrior::read(kitti, Tr), IoError);
}

TEST(MotionPrior, OdometryRefusesANonFinitePrior) {
  IterativeClosestPoint icp("cpu");
  Odometry odometry(icp);
  PointCloud scan;
  scan.push_back(1, 2, 3);
  Pose bad = Pose::Identity();
  bad(0, 3) = std::nan("");
  EXPECT_THROW(odometry.registerFrame(scan, {}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace fpps
