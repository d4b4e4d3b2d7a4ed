// Odometry's parts: the local map stays bounded, deskewing undoes a moving
// scan's distortion, the adaptive threshold follows the model deviation;
// frame to frame equals the plain ICP loop; every backend gives the same
// trajectory; map odometry on the shared KITTI raw frames stays within bounds.
#include "fpps/odometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "fpps/adaptive_threshold.h"
#include "fpps/deskew.h"
#include "fpps/evaluation.h"
#include "fpps/io.h"
#include "fpps/local_map.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "fpps/synthetic_lidar.h"
#include "map/voxel_parts.h"
#include "test_data.h"

namespace fpps {
namespace {

TEST(LocalMap, StaysBoundedOverAThousandFrames) {
  LocalMapOptions o;
  o.voxel_size = 1.0, o.points_per_voxel = 5, o.radius = 20.0;
  LocalMap map(o);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-40, 40);
  // Voxels whose first point lies within r + one diagonal of the vehicle.
  const double reach = o.radius + std::sqrt(3.0) * o.voxel_size;
  const double max_voxels = 4.0 / 3.0 * M_PI * reach * reach * reach;
  std::size_t largest = 0;
  for (int frame = 0; frame < 1000; ++frame) {
    const Eigen::Vector3d position(frame * 1.0, 0, 0);  // 1 km along x
    PointCloud scan;
    for (int i = 0; i < 2000; ++i) scan.push_back(float(position.x()) + u(rng), u(rng), u(rng) / 8);
    map.update(scan, position);
    largest = std::max(largest, map.size());
    ASSERT_LE(double(map.voxels()), max_voxels) << "frame " << frame;
    ASSERT_LE(map.size(), map.voxels() * o.points_per_voxel);
  }
  const PointCloud points = map.points();
  EXPECT_EQ(points.size(), map.size());
  for (std::size_t i = 0; i < points.size(); ++i)  // nothing left behind the vehicle
    ASSERT_LT((points.point(i).cast<double>() - Eigen::Vector3d(999, 0, 0)).norm(), reach);
  std::cout << "[map] largest " << largest << " points, final " << map.size() << " in " << map.voxels() << " voxels\n";
}

TEST(LocalMap, KeepsAtMostTheGivenPointsPerVoxelAndIsDeterministic) {
  LocalMapOptions o;
  o.voxel_size = 0.5, o.points_per_voxel = 3, o.radius = 100;
  LocalMap a(o), b(o);
  PointCloud same;
  for (int i = 0; i < 10; ++i) same.push_back(0.1f + 0.01f * float(i), 0.1f, 0.1f);
  a.update(same, Eigen::Vector3d::Zero());
  EXPECT_EQ(a.size(), 3u);
  EXPECT_EQ(a.points().point(2).x(), 0.1f + 0.01f * 2.0f);  // the first three, in order
  const PointCloud cloud = test::randomCloud(5000, 10, 1);
  a.update(cloud, Eigen::Vector3d::Zero());
  b.update(same, Eigen::Vector3d::Zero());
  b.update(cloud, Eigen::Vector3d::Zero());
  const PointCloud pa = a.points(), pb = b.points();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) ASSERT_EQ(pa.point(i), pb.point(i));
  PointCloud reused = test::randomCloud(pa.size() + 100, 1, 2);  // a larger buffer of other points
  a.points(reused);
  ASSERT_EQ(reused.size(), pa.size());
  for (std::size_t i = 0; i < pa.size(); ++i) ASSERT_EQ(reused.point(i), pa.point(i));
  EXPECT_THROW(LocalMap(LocalMapOptions{0.0, 1, 1}), std::invalid_argument);
}

TEST(LocalMap, VoxelDownsampleKeepsOnePointPerVoxel) {
  const PointCloud c = test::randomCloud(20000, 5, 2);
  const PointCloud d = voxelDownsample(c, 1.0);
  EXPECT_LE(d.size(), 1000u);  // 10 x 10 x 10 voxels
  EXPECT_GT(d.size(), 900u);
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j)
      ASSERT_FALSE((d.point(i).array().floor() == d.point(j).array().floor()).all());
}

// Against the definition, point by point: a voxel's first finite point in
// input order, voxels floored (not truncated: -0.2 and 0.2 are apart) and
// clamped at +-2^20, across the filter's blocks of points.
// Points in a few voxels' range, NaNs among them, some beyond the keys' clamp.
PointCloud voxelFilterCloud() {
  std::mt19937 draw(7);
  std::uniform_real_distribution<float> near(-3, 3);
  PointCloud c;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 3000; ++i) {
    if (i % 97 == 0) c.push_back(nan, near(draw), 0);
    if (i % 401 == 0) c.push_back(float(i) * 1e5f, -2e6f, 1e7f);  // beyond the clamp: one voxel in z
    c.push_back(near(draw), near(draw), near(draw));
  }
  return c;
}

TEST(LocalMap, VoxelDownsampleKeepsEachVoxelsFirstFinitePoint) {
  const PointCloud c = voxelFilterCloud();
  const double size = 0.5;
  std::set<std::array<long, 3>> seen;
  PointCloud expected;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!c.isFinite(i)) continue;
    std::array<long, 3> key;
    for (int a = 0; a < 3; ++a)
      key[std::size_t(a)] = std::clamp(long(std::floor(double(c.point(i)(a)) / size)), -(1L << 20), (1L << 20) - 1);
    if (seen.insert(key).second) expected.push_back(c.point(i));
  }
  const PointCloud d = voxelDownsample(c, size);
  ASSERT_EQ(d.size(), expected.size());
  for (std::size_t i = 0; i < d.size(); ++i) ASSERT_EQ(d.point(i), expected.point(i)) << "point " << i;
}

// The filter in parts, each on its own, joined: the very cloud of one pass,
// wherever the parts split the cloud (inside a run of one voxel's points, empty parts),
// in the memory of the last parts.
TEST(LocalMap, VoxelPartsJoinToTheOnePassFilter) {
  PointCloud c;
  const PointCloud spread = voxelFilterCloud();
  for (std::size_t i = 0; i < spread.size(); ++i)
    for (std::size_t k = 0; k < 1 + i % 3; ++k) c.push_back(spread.point(i));  // runs of one voxel
  const double size = 0.5;
  const PointCloud whole = voxelDownsample(c, size);
  const std::size_t n = c.size();
  std::vector<VoxelPart> parts;
  for (const std::vector<std::size_t>& splits : std::vector<std::vector<std::size_t>>{
           {0, n}, {0, n / 2, n}, {0, n / 2 + 1, n}, {0, 0, 7, n, n}, {0, 100, 2000, 2001, 5000, n}}) {
    parts.resize(splits.size() - 1);
    for (std::size_t p = 0; p + 1 < splits.size(); ++p) filterPart(c, splits[p], splits[p + 1], size, parts[p]);
    const PointCloud joined = joinVoxelParts(parts);
    ASSERT_EQ(joined.size(), whole.size()) << splits.size() - 1 << " parts";
    for (std::size_t i = 0; i < whole.size(); ++i) ASSERT_EQ(joined.point(i), whole.point(i)) << "point " << i;
  }
}

// A scan taken while the sensor moves by M over one turn: the point seen at
// time t (from its azimuth) was seen from pose M^(t - 0.5) of the mid-scan frame.
Eigen::Matrix4d fraction(const Eigen::Matrix4d& M, double s) {
  const Eigen::AngleAxisd r(Eigen::Matrix3d(M.topLeftCorner<3, 3>()));
  Eigen::Matrix4d F = Eigen::Matrix4d::Identity();
  F.topLeftCorner<3, 3>() = Eigen::AngleAxisd(s * r.angle(), r.axis()).toRotationMatrix();
  F.topRightCorner<3, 1>() = s * M.topRightCorner<3, 1>();
  return F;
}

TEST(Deskew, RecoversTheShapeOfAScanTakenWhileMoving) {
  const PointCloud truth = sampleStreetScene(20000, 5, 1);                          // the scene in the mid-scan frame
  const Eigen::Matrix4d M = rigidMotion(0.03, 0, 0, {1.5, 0.1, 0}).cast<double>();  // 15 m/s, turning
  PointCloud skewed;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Eigen::Vector4d p(truth.point(i).x(), truth.point(i).y(), truth.point(i).z(), 1);
    Eigen::Vector4d q = p;
    double t = 0.5, previous = -1;
    for (int k = 0; k < 50 && std::fabs(t - previous) > 1e-12; ++k) {  // t depends on where the point appears
      previous = t;
      t = 0.5 * (1 - std::atan2(q.y(), q.x()) / M_PI);
      q = fraction(M, t - 0.5).inverse() * p;
    }
    // The seam behind the car is ambiguous; so are points whose time did not settle.
    if (std::fabs(t - previous) > 1e-9 || std::fabs(std::atan2(q.y(), q.x())) > 0.97 * M_PI) continue;
    skewed.push_back(q.head<3>().cast<float>());
    kept.push_back(i);
  }
  const PointCloud fixed = deskew(skewed, azimuthTimes(skewed), M);
  double before = 0, after = 0;
  for (std::size_t j = 0; j < kept.size(); ++j) {
    before = std::max(before, double((skewed.point(j) - truth.point(kept[j])).norm()));
    after = std::max(after, double((fixed.point(j) - truth.point(kept[j])).norm()));
  }
  std::cout << "[deskew] largest displacement " << before << " m before, " << after << " m after\n";
  EXPECT_GT(before, 0.5);
  EXPECT_LT(after, 1e-3);
  // Standing still changes nothing.
  const PointCloud still = deskew(skewed, azimuthTimes(skewed), Pose::Identity());
  for (std::size_t j = 0; j < skewed.size(); j += 97) EXPECT_EQ(still.point(j), skewed.point(j));
  EXPECT_THROW(deskew(skewed, {}, M), std::invalid_argument);
}

TEST(AdaptiveThreshold, IsTheRmsOfTheModelDeviationAboveTheMinimumMotion) {
  AdaptiveThreshold a(2.0, 0.1, 100.0);
  EXPECT_EQ(a.sigma(), 2.0);
  a.update(Pose::Identity());  // no deviation: no sample
  EXPECT_EQ(a.samples(), 0u);
  Pose d = Pose::Identity();
  d(0, 3) = 0.3;
  a.update(d);
  d(0, 3) = 0.4;
  a.update(d);
  EXPECT_NEAR(a.sigma(), std::sqrt((0.09 + 0.16) / 2), 1e-12);
  // A rotation counts at the sensor's range: 0.1 deg at 100 m is 0.1745 m.
  AdaptiveThreshold r(2.0, 0.1, 100.0);
  Pose yaw = Pose::Identity();
  yaw.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.1 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  r.update(yaw);
  EXPECT_NEAR(r.sigma(), 2 * 100 * std::sin(0.05 * M_PI / 180), 1e-5);
}

// With max_range 0 the rotation counts at each frame's own reach.
TEST(AdaptiveThreshold, MeasuresTheRotationAtTheFramesRangeWhereNoMaxRangeIsSet) {
  AdaptiveThreshold a(2.0, 0.1, 0.0);
  Pose yaw = Pose::Identity();
  yaw.topLeftCorner<3, 3>() = Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  a.update(yaw, 20.0);
  EXPECT_NEAR(a.sigma(), 2 * 20 * std::sin(0.5 * M_PI / 180), 1e-12);
  EXPECT_THROW(a.update(yaw), std::invalid_argument);  // no range given, none set
}

// A window keeps the RMS of the latest samples only (the coarse stage's
// measure); without one it is over all (KISS-ICP's).
TEST(AdaptiveThreshold, AWindowKeepsTheLatestSamplesOnly) {
  AdaptiveThreshold all(2.0, 0.1, 100.0), latest(2.0, 0.1, 100.0, 2);
  for (double x : {3.0, 0.3, 0.4}) {
    Pose d = Pose::Identity();
    d(0, 3) = x;
    all.update(d), latest.update(d);
  }
  EXPECT_NEAR(all.sigma(), std::sqrt((9.0 + 0.09 + 0.16) / 3), 1e-12);
  EXPECT_NEAR(latest.sigma(), std::sqrt((0.09 + 0.16) / 2), 1e-12);
  EXPECT_EQ(latest.samples(), 3u);
}

TEST(ScaledMotion, IsThatShareOfTheRotationAndTranslation) {
  Pose m = Pose::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(1, -2, 0.5);
  const Pose half = scaledMotion(m, 0.5);
  const Eigen::AngleAxisd turn(Eigen::Matrix3d(half.topLeftCorner<3, 3>()));
  EXPECT_NEAR(turn.angle(), 0.2, 1e-12);
  EXPECT_TRUE(turn.axis().isApprox(Eigen::Vector3d(1, 2, 3).normalized(), 1e-12));
  EXPECT_TRUE((half.topRightCorner<3, 1>().isApprox(Eigen::Vector3d(0.5, -1, 0.25), 1e-15)));
  EXPECT_TRUE(scaledMotion(m, 0).isApprox(Pose::Identity(), 1e-15));
  EXPECT_TRUE(scaledMotion(m, 1).isApprox(m, 1e-12));
}

using test::paperIcp;

// A frame that cannot be registered (its points on one line: degenerate) is
// posed by the prediction, flagged, kept out of the map, and the frames
// after it register as before.
TEST(Odometry, AFrameThatCannotBeRegisteredIsFlaggedAndTheRunGoesOn) {
  SyntheticLidarOptions sim;
  sim.frames = 8;
  sim.seed = 2;
  const SyntheticSequence drive = simulateLidarSequence(sim);
  IterativeClosestPoint icp = paperIcp("cpu", Method::PointToPlane);
  Odometry odometry(icp);
  PointCloud away;
  for (int i = 0; i < 200; ++i) away.push_back(2.0f + 0.1f * float(i), 0.0f, -1.73f);  // along the road
  std::size_t map_before = 0;
  for (std::size_t k = 0; k < drive.scans.size(); ++k) {
    if (k == 4) map_before = odometry.localMap().size();
    const Pose pose = odometry.registerFrame(k == 4 ? away : drive.scans[k]);
    if (k == 4) {
      const Pose prediction = odometry.poses()[3] * odometry.frames()[2].motion;
      EXPECT_TRUE(pose.isApprox(prediction, 1e-12)) << "posed by the constant-velocity prediction";
      EXPECT_EQ(odometry.localMap().size(), map_before) << "kept out of the map";
    }
  }
  ASSERT_EQ(odometry.frames().size(), 7u);
  EXPECT_EQ(odometry.unregisteredFrames(), 1u);
  EXPECT_FALSE(odometry.frames()[3].registered);
  EXPECT_EQ(odometry.frames()[3].stop, StopReason::Degenerate);
  EXPECT_FALSE(odometry.frames()[3].converged);
  for (std::size_t k : {5u, 6u, 7u}) {
    EXPECT_TRUE(odometry.frames()[k - 1].registered) << k;
    const Pose e = drive.velodyne_poses[k].inverse() * odometry.poses()[k];
    EXPECT_LT((e.topRightCorner<3, 1>().norm()), 0.05) << "frame " << k << " after the unregistered one";
  }
}

// Constant velocity by time: after a gap half the last, half the last motion;
// the same scans at a steady rate (or without stamps) predict by frame.
TEST(Odometry, PredictsByTimeWhereScansHaveStamps) {
  SyntheticLidarOptions sim;
  sim.frames = 4;
  const SyntheticSequence drive = simulateLidarSequence(sim);
  auto run = [&](const std::vector<double>& stamps, bool by_time) {
    IterativeClosestPoint icp = paperIcp("cpu", Method::PointToPlane);
    OdometryOptions o;
    o.by_time = by_time;
    o.coarse_to_fine = false;
    Odometry odometry(icp, o);
    for (std::size_t k = 0; k < drive.scans.size(); ++k)
      odometry.registerFrame(drive.scans[k], {}, std::nullopt,
                             stamps.empty() ? std::nullopt : std::optional<double>(stamps[k]));
    return odometry.poses();
  };
  const Trajectory plain = run({}, true);
  EXPECT_EQ(run({0.0, 0.1, 0.2, 0.3}, true), plain) << "a steady rate is constant velocity by frame";
  EXPECT_EQ(run({0.0, 0.1, 0.15, 0.2}, false), plain) << "by frame when asked";
  const Trajectory irregular = run({0.0, 0.1, 0.15, 0.2}, true);
  EXPECT_NE(irregular, plain);
  for (std::size_t k = 0; k < 4; ++k) {  // the synthetic scans are where they are, whatever the stamps say
    const Pose e = drive.velodyne_poses[k].inverse() * irregular[k];
    EXPECT_LT((e.topRightCorner<3, 1>().norm()), 0.05) << k;
  }
}

TEST(Odometry, FrameToFrameEqualsThePlainIcpLoop) {
  const std::string dir = test::dataDir() + "/kitti_raw_0005/sequences/00";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  OdometryOptions o;
  o.map = MapMode::Frame;
  o.last = 4;
  o.coarse_to_fine = false;  // the plain loop: one align a frame
  IterativeClosestPoint icp = paperIcp("cpu");
  const OdometryResult r = runOdometry(seq, icp, o);
  ASSERT_EQ(r.frames.size(), 4u);
  IterativeClosestPoint plain = paperIcp("cpu");
  Pose velocity = Pose::Identity();
  for (std::size_t i = 0; i < 4; ++i) {  // target frame i, frame i+1 sampled with seed i+1, previous motion
    plain.setInputTarget(readCloud(seq.scans[i]));
    plain.setInputSource(randomSample(finitePoints(readCloud(seq.scans[i + 1])), 4096, i + 1));
    plain.setTransformationMatrix(velocity.cast<float>());
    velocity = plain.align().cast<double>();
    EXPECT_EQ(r.frames[i].motion, velocity) << "frame " << i + 1;
    EXPECT_EQ(r.frames[i].iterations, plain.getIterations());
  }
}

// Each scan enters the map at the next frame (beside its source's
// preparation); the map as seen from outside always holds the latest scan.
TEST(Odometry, TheLocalMapHoldsTheLatestScan) {
  const std::string dir = test::dataDir() + "/kitti_raw_0005/sequences/00";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  IterativeClosestPoint icp = paperIcp("cpu", Method::PointToPlane);
  OdometryOptions o;
  Odometry odometry(icp, o);
  LocalMap expected(o.local_map);
  for (std::size_t i = 0; i < 3; ++i) {
    const PointCloud scan = readCloud(seq.scans[i]);
    const std::size_t before = expected.size();
    const Pose pose = odometry.registerFrame(scan);
    if (i > 0) {
      EXPECT_EQ(odometry.frames().back().target_points, before) << "frame " << i << "'s target: the map so far";
    }
    expected.update(transformed(voxelDownsample(finitePoints(scan), o.map_voxel), pose.cast<float>()),
                    pose.topRightCorner<3, 1>());
    const PointCloud a = odometry.localMap().points(), b = expected.points();
    ASSERT_EQ(a.size(), b.size()) << "frame " << i;
    for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a.point(k), b.point(k)) << "frame " << i;
  }
}

TEST(Odometry, EveryBackendGivesTheSameTrajectoryInBothMapModes) {
  const std::string dir = test::dataDir() + "/kitti_raw_0005/sequences/00";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  for (MapMode mode : {MapMode::Frame, MapMode::Local}) {
    OdometryOptions o;
    o.map = mode;
    o.last = 3;
    o.deskew = true;
    Trajectory reference;
    for (const std::string& backend : test::runnableBackends()) {
      IterativeClosestPoint icp = paperIcp(backend, Method::PointToPlane);
      const OdometryResult r = runOdometry(seq, icp, o);
      ASSERT_EQ(r.velodyne_poses.size(), 4u);
      if (reference.empty()) reference = r.velodyne_poses;
      for (std::size_t i = 0; i < reference.size(); ++i)
        EXPECT_EQ(r.velodyne_poses[i], reference[i]) << backend << " frame " << i;
    }
  }
}

// The 20 shared frames of the raw drive (~9 m): local-map odometry with its
// measured accuracy. Bounds from measurement with margin: a broken map
// (wrong frame, no update) or a broken prediction fails them.
TEST(Odometry, LocalMapOnTheSharedRawDriveStaysWithinMeasuredBounds) {
  const std::string dir = test::dataDir() + "/kitti_raw_0005/sequences/00";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  ASSERT_TRUE(seq.ground_truth.has_value());
  for (bool deskewed : {false, true}) {
    OdometryOptions o;
    o.map = MapMode::Local;
    o.deskew = deskewed;
    o.source_voxel = 1.0;
    IterativeClosestPoint icp = paperIcp("cpu", Method::PointToPlane);
    const OdometryResult r = runOdometry(seq, icp, o);
    ASSERT_EQ(r.velodyne_poses.size(), 20u);
    const Trajectory gt(seq.ground_truth->begin(), seq.ground_truth->begin() + 20);
    const double ate = absoluteTrajectoryError(r.velodyne_poses, gt);
    double worst_rot = 0, map_ms = 0;
    for (const auto& e : relativePoseErrors(r.velodyne_poses, gt)) worst_rot = std::max(worst_rot, e.rotation_deg);
    for (const auto& f : r.frames) map_ms += f.map_ms / double(r.frames.size());
    std::cout << "[map odometry] deskew " << deskewed << ": ATE " << ate << " m, worst rotation " << worst_rot
              << " deg, map " << map_ms << " ms/frame\n";
    EXPECT_LT(ate, 0.45);       // measured 0.29 m (0.25 deskewed)
    EXPECT_LT(worst_rot, 0.3);  // measured 0.16 deg (0.18)
  }
}

// A real Livox Avia held by hand (livox_avia 00: 70 x 77 degrees, 3.4-5k
// points a keyframe, turning 7 degrees between keyframes at the median): the
// defaults follow it past frame 35, where a degenerate frame once ended the
// run, every frame registered (measured ATE 0.13 m over frames 0-60). The
// last align of a frame often ends in a 2-cycle, a correspondence at the
// max distance going in and out: odometry's settings stop it there, PCL's
// iterate it to the cap.
TEST(Odometry, TheDefaultsFollowAHandheldLivoxAviaAndStopWherePosesAlternate) {
  const std::string dir = test::dataDir() + "/livox_avia/sequences/00";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  ASSERT_TRUE(seq.ground_truth.has_value());
  OdometryOptions o;
  o.last = 60;
  int aligns = 0, poor = 0;  // poor: frames that took the coarse-to-fine routes
  auto run = [&](bool stop_alternating, int& alternating, int& iterations) {
    IcpSettings s = IcpSettings::odometry();
    s.stop_alternating = stop_alternating;
    IterativeClosestPoint icp("cpu");
    icp.setSettings(s);
    const OdometryResult r = runOdometry(seq, icp, o);
    alternating = iterations = 0;
    for (const FrameResult& f : r.frames) {
      EXPECT_TRUE(f.registered) << "frame " << f.frame;
      alternating += f.stop == StopReason::Alternating;
      iterations += f.iterations;
      if (stop_alternating && f.aligns > 1) aligns += f.aligns, ++poor;
    }
    return r;
  };
  int alternating = 0, iterations = 0, pcl_alternating = 0, pcl_iterations = 0;
  const OdometryResult r = run(true, alternating, iterations);
  ASSERT_EQ(r.velodyne_poses.size(), 61u);
  const Trajectory gt(seq.ground_truth->begin(), seq.ground_truth->begin() + 61);
  const double ate = absoluteTrajectoryError(r.velodyne_poses, gt);
  run(false, pcl_alternating, pcl_iterations);
  std::cout << "[livox_avia 00, frames 0-60] ATE " << ate << " m; last aligns stopped alternating: " << alternating
            << ", their iterations " << iterations << " (without the stop " << pcl_iterations << ")\n";
  EXPECT_LT(ate, 0.3);
  EXPECT_GE(alternating, 3);
  EXPECT_EQ(pcl_alternating, 0);
  EXPECT_LT(iterations, pcl_iterations);
  // Where the routes from the prediction and from the last pose agree, the
  // third (straight from the prediction) is skipped: 4 or 5 aligns, not 5 or 6.
  ASSERT_GT(poor, 30);
  std::cout << "[livox_avia 00, frames 0-60] " << poor << " frames by the routes, " << double(aligns) / poor
            << " aligns each\n";
  EXPECT_LT(double(aligns) / poor, 4.8);
}

// KITTI seq 07 (trustworthy ground truth, ~0.1 m steps): the default local
// map (0.3 m voxels of 2 points, scans entering it at 0.4 m) keeps every
// frame within a centimetre (measured 0.63, 0.86, 0.19, 0.78 cm; the former
// 1 m voxels of 10 points 0.5-1.3 cm), and so does the map with the previous
// scan whole.
//
// What the map adds, frame by frame: it grows with every scan entered (a
// working map, not the previous scan alone), and with_last_scan's target is
// the map plus exactly the previous scan.
TEST(Odometry, DefaultLocalMapIsWithinACentimetreOnKittiSeq07) {
  const std::string dir = test::dataDir() + "/kitti/sequences/07";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  for (bool with_last_scan : {false, true}) {
    OdometryOptions o;
    o.with_last_scan = with_last_scan;
    IterativeClosestPoint icp = paperIcp("cpu", Method::PointToPlane);
    Odometry odometry(icp, o);
    std::size_t map_before = 0, previous_scan = 0;
    for (std::size_t i = 0; i < seq.scans.size(); ++i) {
      const PointCloud scan = seq.readScan(i).points;
      const std::size_t map = i ? odometry.localMap().size() : 0;  // the map frame i registers against
      odometry.registerFrame(scan);
      if (i) {
        const FrameResult& f = odometry.frames().back();
        EXPECT_LT(map, scan.size()) << "the map holds thinned scans";
        EXPECT_EQ(f.target_points, map + (with_last_scan ? previous_scan : 0)) << "frame " << i;
        const Pose err = seq.groundTruthMotion(i - 1, i).inverse() * f.motion;
        std::cout << "[seq07 map" << (with_last_scan ? "+scan" : "") << "] pair " << i - 1 << "-" << i << ": "
                  << err.block(0, 3, 3, 1).norm() * 100 << " cm, " << rotationAngleDeg(err) << " deg, map " << map
                  << " points\n";
        EXPECT_LT(err.block(0, 3, 3, 1).norm(), 0.01);
        EXPECT_LT(rotationAngleDeg(err), 0.1);
      }
      if (i > 1) {
        EXPECT_GT(map, map_before) << "frame " << i << ": the last scan entered the map";
      }
      map_before = map;
      previous_scan = scan.size();
    }
    EXPECT_EQ(odometry.frames().size(), 4u);
  }
}

// On the synthetic drive (30 frames, ~25 m of street with a turn),
// registering against the map ends closer to the truth than registering scan
// to scan. (On the raw drive's 20 frames the two are within OXTS's noise of
// each other, and over its 154 frames frame to frame has the lower drift:
// docs/odometry.md.)
TEST(Odometry, LocalMapBeatsFrameToFrameOnTheSyntheticDrive) {
  SyntheticLidarOptions sim;
  sim.frames = 30;
  sim.seed = 4;
  const SyntheticSequence drive = simulateLidarSequence(sim);
  auto ate = [&](MapMode mode) {
    OdometryOptions o;
    o.map = mode;
    IterativeClosestPoint icp = paperIcp("cpu", Method::PointToPlane);
    Odometry odometry(icp, o);
    for (const PointCloud& scan : drive.scans) odometry.registerFrame(scan);
    return absoluteTrajectoryError(odometry.poses(), drive.velodyne_poses);
  };
  const double map = ate(MapMode::Local), frame = ate(MapMode::Frame);
  std::cout << "[synthetic drive, 30 frames] ATE: local map " << map * 100 << " cm, frame to frame " << frame * 100
            << " cm\n";
  EXPECT_LT(map, 0.5 * frame);
}

// The narrow-field sensor swung +-4 degrees a frame: the frames that take the
// coarse-to-fine routes align every fourth source point at the coarse stage
// (the whole source at the fine one), and the run stays within 10 cm.
TEST(Odometry, TheCoarseStageAlignsAQuarterOfTheSource) {
  SyntheticLidarOptions s;
  s.frames = 12;
  s.sensor = SyntheticSensor::Rosette;
  s.heading_swing_deg = 4;
  const SyntheticSequence seq = simulateLidarSequence(s);
  IterativeClosestPoint icp("cpu");
  icp.setSettings(IcpSettings::odometry());
  Odometry odometry(icp);
  for (const PointCloud& scan : seq.scans) odometry.registerFrame(scan);
  int routed = 0;
  for (const FrameResult& f : odometry.frames()) {
    SCOPED_TRACE("frame " + std::to_string(f.frame));
    ASSERT_GE(f.source_points, 4 * kCoarsePoints);
    if (f.aligns < 4) {
      EXPECT_EQ(f.coarse_points, 0u);
      continue;
    }
    ++routed;
    EXPECT_EQ(f.coarse_points, (f.source_points + kCoarseStride - 1) / kCoarseStride);
    EXPECT_TRUE(f.registered);
  }
  EXPECT_GE(routed, 6) << "frames by the two coarse-to-fine routes";
  EXPECT_LT(absoluteTrajectoryError(odometry.poses(), seq.velodyne_poses), 0.1);
}

}  // namespace
}  // namespace fpps
