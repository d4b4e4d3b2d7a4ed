// Sequences, pose files, the synthetic LiDAR, the KITTI metric and odometry.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <optional>

#include "cli_helpers.h"
#include "fpps/evaluation.h"
#include "fpps/io.h"
#include "fpps/odometry.h"
#include "fpps/synthetic.h"
#include "fpps/synthetic_lidar.h"
#include "test_data.h"

namespace fpps {
namespace {

std::string tempDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "fpps_seq_" + name;
  std::system(("rm -rf " + d + " && mkdir -p " + d).c_str());
  return d;
}

Trajectory straightLine(std::size_t n, double step, double yaw_per_frame = 0) {
  Trajectory t;
  Pose P = Pose::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    t.push_back(P);
    P = P * rigidMotion(yaw_per_frame, 0, 0, {0, 0, step}).cast<double>();
  }
  return t;
}

TEST(Sequence, PoseFilesRoundTrip) {
  Trajectory t = straightLine(5, 0.8, 0.01);
  const std::string dir = tempDir("poses");
  writeKittiPoses(dir + "/p.txt", t);
  const Trajectory k = readKittiPoses(dir + "/p.txt");
  ASSERT_EQ(k.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_TRUE(k[i].isApprox(t[i], 1e-8));
  writeTumPoses(dir + "/p.tum", t, {0.0, 0.1, 0.2, 0.3, 0.4});
  const Trajectory u = readTumPoses(dir + "/p.tum");
  ASSERT_EQ(u.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_TRUE(u[i].isApprox(t[i], 1e-7));
  EXPECT_THROW(parseKittiPoses("1 2 3\n", "p"), IoError);
  EXPECT_THROW(parseKittiPoses("1 0 0 0 0 1 0 0 0 0 1 x\n", "p"), IoError);
}

TEST(Sequence, CalibAndTimes) {
  const Eigen::Matrix4d Tr = parseKittiCalibTr("P0: 1 2 3\nTr: 0 -1 0 0 0 0 -1 0 1 0 0 -0.3\n", "calib");
  EXPECT_EQ(Tr(2, 0), 1.0);
  EXPECT_EQ(Tr(2, 3), -0.3);
  EXPECT_EQ(parseKittiCalibTr("P0: 1 2\n", "calib"), Eigen::Matrix4d::Identity());
  EXPECT_THROW(parseKittiCalibTr("Tr: 1 2 3\n", "calib"), IoError);
  EXPECT_EQ(parseTimes("0.0\n0.1\n", "t").size(), 2u);
  EXPECT_THROW(parseTimes("0.0 1\n", "t"), IoError);
}

// A copy of a KITTI sequence whose calib.txt has only P0-P3: its camera-frame
// poses cannot be compared with Velodyne-frame estimates. The reader sets the
// ground truth aside and says why; the tools warn and print no ground-truth
// figures; --velodyne-poses declares the poses Velodyne-frame.
TEST(Sequence, GroundTruthWithoutTrIsSetAsideWithAReason) {
  SyntheticLidarOptions so;
  so.frames = 4;
  const std::string root = tempDir("no_tr");
  const std::string dir = writeSyntheticKitti(root, "00", so);
  std::ofstream(dir + "/calib.txt") << "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nP1: 1 0 0 0 0 1 0 0 0 0 1 0\n";
  const Sequence plain = readSequence(dir);
  EXPECT_FALSE(plain.ground_truth.has_value());
  EXPECT_NE(plain.ground_truth_warning.find("calib.txt has no Tr line"), std::string::npos)
      << plain.ground_truth_warning;
  SequenceOptions velodyne;
  velodyne.velodyne_poses = true;
  const Sequence declared = readSequence(dir, velodyne);
  ASSERT_TRUE(declared.ground_truth.has_value());
  EXPECT_TRUE(declared.ground_truth_warning.empty());
  EXPECT_EQ(declared.velo_to_cam, Eigen::Matrix4d::Identity());

  const auto warned = test::runCli("odometry " + dir + " --map frame");
  ASSERT_EQ(warned.status, 0) << warned.err;
  EXPECT_NE(warned.err.find("warning: "), std::string::npos) << warned.err;
  EXPECT_NE(warned.out.find("no ground truth: accuracy not evaluated"), std::string::npos) << warned.out;
  EXPECT_EQ(warned.out.find("absolute trajectory error"), std::string::npos) << warned.out;
  const auto bench = test::runCli("bench " + dir + " --engines cpu --frames 0:2");
  ASSERT_EQ(bench.status, 0) << bench.err;
  EXPECT_NE(bench.err.find("has no Tr line"), std::string::npos) << bench.err;
  const auto trusted = test::runCli("odometry " + dir + " --map frame --velodyne-poses");
  ASSERT_EQ(trusted.status, 0) << trusted.err;
  EXPECT_NE(trusted.out.find("absolute trajectory error"), std::string::npos) << trusted.out;
}

TEST(Sequence, ReadsTheRealKittiLayoutWithGroundTruth) {
  const std::string dir = test::dataDir() + "/kitti/sequences/07";
  FPPS_REQUIRE_FILE(dir);
  const Sequence s = readSequence(dir);
  EXPECT_EQ(s.name, "07");
  EXPECT_EQ(s.scans.size(), 5u);
  ASSERT_TRUE(s.ground_truth.has_value());
  const Pose m = s.groundTruthMotion(0, 1);
  EXPECT_GT(m(0, 3), 0.05);  // driving forward along the Velodyne's x
  EXPECT_LT(m.block(0, 3, 3, 1).norm(), 0.2);
  EXPECT_EQ(findSequences(test::dataDir() + "/kitti").size(), 2u);
  EXPECT_THROW(readSequence("/nonexistent"), IoError);
  EXPECT_THROW(findSequences("/nonexistent"), IoError);  // not a one-sequence answer for a folder that is not there
}

TEST(SyntheticLidar, IsDeterministicAndLooksLikeAKittiScan) {
  SyntheticLidarOptions o;
  o.frames = 3;
  o.seed = 4;
  const SyntheticSequence a = simulateLidarSequence(o), b = simulateLidarSequence(o);
  ASSERT_EQ(a.scans.size(), 3u);
  for (std::size_t f = 0; f < 3; ++f) {
    ASSERT_EQ(a.scans[f].size(), b.scans[f].size());
    EXPECT_EQ(0, std::memcmp(a.scans[f].data(), b.scans[f].data(), a.scans[f].size() * 16));
    const PointCloud& c = a.scans[f];
    EXPECT_GT(c.size(), 100000u);
    EXPECT_LT(c.size(), 135000u);
    // The road is 1.73 m below the sensor; ranges reach tens of metres.
    std::vector<float> z, range;
    for (std::size_t i = 0; i < c.size(); ++i) {
      z.push_back(c.point(i).z());
      range.push_back(c.point(i).norm());
    }
    std::sort(z.begin(), z.end());
    std::sort(range.begin(), range.end());
    EXPECT_NEAR(z[z.size() / 5], -1.73, 0.15);
    EXPECT_GT(range[range.size() * 9 / 10], 15.0f);
    EXPECT_LT(range.back(), 120.5f);
  }
  const double step = (a.velodyne_poses[1].topRightCorner<3, 1>() - a.velodyne_poses[0].topRightCorner<3, 1>()).norm();
  EXPECT_GE(step, 0.45);
  EXPECT_LE(step, 1.25);
  o.seed = 5;
  EXPECT_NE(simulateLidarSequence(o).scans[0].size(), a.scans[0].size());
}

TEST(Metrics, HandComputedValues) {
  const Trajectory gt = straightLine(301, 1.0);  // 300 m straight
  Trajectory est;
  for (const Pose& P : gt) {
    Pose Q = P;
    Q.topRightCorner<3, 1>() *= 0.99;  // 1% short everywhere
    est.push_back(Q);
  }
  const KittiMetric k = kittiOdometryError(est, gt, {100, 200});
  // As the devkit counts (a segment ends at the first frame strictly beyond
  // its length, so a 100 m one spans 101 m here): starts every 10 frames, 20
  // for 100 m (0..190), 10 for 200 m (0..90); each 1 % of 101 m (201 m) over
  // 100 m (200 m): (20 * 1.01 + 10 * 1.005) / 30.
  EXPECT_EQ(k.segments, 30u);
  EXPECT_NEAR(k.translation_percent, (20 * 1.01 + 10 * 1.005) / 30, 1e-9);
  EXPECT_NEAR(k.rotation_deg_per_m, 0.0, 1e-9);
  // ATE: frame i is off by 0.01 i, RMS over i = 0..300.
  double sum = 0;
  for (int i = 0; i <= 300; ++i) sum += (0.01 * i) * (0.01 * i);
  EXPECT_NEAR(absoluteTrajectoryError(est, gt), std::sqrt(sum / 301), 1e-9);
  const auto rpe = relativePoseErrors(est, gt);
  EXPECT_NEAR(rpe[0].translation_m, 0.01, 1e-9);
  // A rotation error of 0.1 degrees per frame.
  const Trajectory turning = straightLine(101, 1.0, 0.1 * M_PI / 180);
  EXPECT_NEAR(relativePoseErrors(turning, straightLine(101, 1.0))[5].rotation_deg, 0.1, 2e-3);  // float motions
  EXPECT_EQ(defaultSegmentLengths(straightLine(20, 1.0)).front(), 10.0);
  EXPECT_THROW(absoluteTrajectoryError(gt, est.empty() ? gt : Trajectory(gt.begin(), gt.begin() + 5)),
               std::invalid_argument);
}

// Point-to-point ICP on these scans underestimates each step by ~0.15-0.25 m
// (ground rings pull towards zero motion, as on KITTI, where the same ICP
// stops 3-10 cm short of 0.1 m steps); the bounds are set from measurement
// with margin and would catch a broken chain, frame or sign.
TEST(Odometry, SyntheticSequenceStaysWithinTheMeasuredDriftBound) {
  SyntheticLidarOptions so;
  so.frames = 8;
  const Sequence seq = readSequence(writeSyntheticKitti(tempDir("synth"), "00", so));
  ASSERT_TRUE(seq.ground_truth.has_value());
  IterativeClosestPoint icp("cpu");
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  OdometryOptions o;
  o.constant_velocity = true;
  o.map = MapMode::Frame;
  const OdometryResult r = runOdometry(seq, icp, o);
  ASSERT_EQ(r.velodyne_poses.size(), 8u);
  const Trajectory cam = toCameraPoses(r.velodyne_poses, seq.velo_to_cam, (*seq.ground_truth)[0]);
  const auto errors = relativePoseErrors(cam, *seq.ground_truth);
  for (const auto& e : errors) {
    EXPECT_LT(e.translation_m, 0.35);
    EXPECT_LT(e.rotation_deg, 0.3);
  }
  for (const auto& f : r.frames) EXPECT_TRUE(f.converged);
}

TEST(Odometry, RealKittiSeq07RunsEndToEnd) {
  const std::string dir = test::dataDir() + "/kitti/sequences/07";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  // Measured per frame (the paper's frame-to-frame point-to-point stops 4-10 cm
  // short of these 9-10 cm steps): each frame is held to its own error plus
  // 3 mm and 0.01 deg, so a regression of a few millimetres in any frame fails.
  const double measured_cm[4] = {3.787, 5.347, 7.742, 9.937}, measured_deg[4] = {0.0212, 0.0302, 0.0484, 0.2123};
  std::optional<Trajectory> first;
  for (const std::string& backend : test::runnableBackends()) {
    IterativeClosestPoint icp(backend);
    icp.setMaximumIterations(50);
    icp.setMaxCorrespondenceDistance(1.0);
    icp.setTransformationEpsilon(1e-5);
    OdometryOptions o;
    o.constant_velocity = false;
    o.map = MapMode::Frame;  // the paper's frame-to-frame point-to-point
    const OdometryResult r = runOdometry(seq, icp, o);
    const Trajectory cam = toCameraPoses(r.velodyne_poses, seq.velo_to_cam, (*seq.ground_truth)[0]);
    const auto errors = relativePoseErrors(cam, *seq.ground_truth);
    ASSERT_EQ(errors.size(), 4u);
    ASSERT_EQ(r.frames.size(), 4u);
    for (std::size_t i = 0; i < errors.size(); ++i) {
      EXPECT_LT(errors[i].translation_m * 100, measured_cm[i] + 0.3) << backend << " frame " << i + 1;
      EXPECT_LT(errors[i].rotation_deg, measured_deg[i] + 0.01) << backend << " frame " << i + 1;
      const Eigen::Vector3d truth = seq.groundTruthMotion(i, i + 1).block<3, 1>(0, 3),
                            estimate = r.frames[i].motion.block<3, 1>(0, 3);
      EXPECT_GT(estimate.dot(truth), 0.0) << "frame " << i + 1 << " moves the right way";
    }
    // Every backend's trajectory is the first one's, bit for bit.
    if (!first)
      first = r.velodyne_poses;
    else
      for (std::size_t i = 0; i < first->size(); ++i)
        EXPECT_TRUE((*first)[i] == r.velodyne_poses[i]) << backend << " pose " << i << " differs";
  }
}

TEST(Odometry, CommandLineSynthOdometryEvalPlot) {
  const std::string root = tempDir("cli");
  ASSERT_EQ(test::runCli("synth --out " + root + " --frames 4 --seed 2").status, 0);
  const auto r = test::runCli("odometry " + root + "/sequences/00 --backend cpu --poses " + root + "/est.txt --csv " +
                              root + "/frames.csv --tum " + root + "/est.tum");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("KITTI metric"), std::string::npos) << r.out;
  EXPECT_EQ(readKittiPoses(root + "/est.txt").size(), 4u);
  EXPECT_NE(test::slurp(root + "/frames.csv").find("trans_err_m"), std::string::npos);
  for (const char* column : {"std_rx_rad", "std_ry_rad", "std_rz_rad", "std_tx_m", "std_ty_m", "std_tz_m"}) {
    const auto sd = test::csvColumn(root + "/frames.csv", column);  // the estimate's covariance, per frame
    ASSERT_EQ(sd.size(), 3u) << column;                             // the frames after the first
    for (std::size_t i = 0; i < sd.size(); ++i) {
      EXPECT_GT(std::stod(sd[i]), 0.0) << column << " frame " << i;
      EXPECT_LT(std::stod(sd[i]), 0.01) << column << " frame " << i;
    }
  }
  const auto e =
      test::runCli("eval --poses " + root + "/est.txt --gt " + root + "/poses/00.txt --plot " + root + "/p.svg");
  ASSERT_EQ(e.status, 0) << e.err;
  EXPECT_NE(test::slurp(root + "/p.svg").find("<polyline"), std::string::npos);
  EXPECT_EQ(test::runCli("odometry /nonexistent").status, 1);
  EXPECT_EQ(test::runCli("odometry --frames 3").status, 2);
  EXPECT_EQ(test::runCli("eval --poses " + root + "/frames.csv --gt " + root + "/poses/00.txt").status, 1);
}

}  // namespace
}  // namespace fpps
