// Localization in a prior map: a synthetic drive's odd frames against a map
// of its even frames at their true poses (known to the millimetre), a frame
// that does not land reported lost, a wrong first pose found by the search or
// reported, and the same poses from every backend.
#include "fpps/localizer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <memory>
#include <random>

#include "cli_helpers.h"
#include "fpps/evaluation.h"
#include "fpps/io.h"
#include "fpps/synthetic_lidar.h"
#include "test_data.h"

namespace fpps {
namespace {

struct Drive {
  Sequence seq;
  Trajectory truth;  // map <- Velodyne, frame 0 the identity
};

// Written once per process: 16 frames of the simulated street.
const Drive& drive() {
  static const Drive d = [] {
    SyntheticLidarOptions o;
    o.frames = 16;
    o.seed = 3;
    const std::string root = ::testing::TempDir() + "fpps_localizer_" + std::to_string(::getpid());
    Drive out{readSequence(writeSyntheticKitti(root, "00", o)), simulateLidarSequence(o).velodyne_poses};
    return out;
  }();
  return d;
}

std::shared_ptr<const PointCloud> evenFramesMap() {
  std::vector<std::size_t> even;
  for (std::size_t i = 0; i < drive().truth.size(); i += 2) even.push_back(i);
  return std::make_shared<const PointCloud>(buildMap(drive().seq, drive().truth, even, 0.1));
}

IterativeClosestPoint planeIcp(const std::string& backend) {
  return test::paperIcp(backend, Method::PointToPlane);
}

Pose offset(double dx, double dy, double yaw_deg) {
  Pose p = Pose::Identity();
  p.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.topRightCorner<3, 1>() = Eigen::Vector3d(dx, dy, 0);
  return p;
}

double translationError(const Pose& a, const Pose& b) {
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}

// The odd frames from their first pose 1 m and 5 degrees off; returns each frame's result.
std::vector<LocalizedFrame> localizeOddFrames(const std::string& backend, const Pose& first_offset) {
  IterativeClosestPoint icp = planeIcp(backend);
  Localizer localizer(icp, evenFramesMap(), drive().truth[1] * first_offset);
  for (std::size_t i = 1; i < drive().truth.size(); i += 2) localizer.localize(drive().seq.readScan(i).points);
  return localizer.frames();
}

TEST(Localizer, OddFramesLandWithinMillimetresOfTheirKnownPoses) {
  const auto frames = localizeOddFrames("cpu", offset(0.7, 0.7, 5));
  ASSERT_EQ(frames.size(), 8u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Pose& truth = drive().truth[2 * k + 1];
    const double t = translationError(frames[k].pose, truth);
    const double r = rotationAngleDeg(truth.inverse() * frames[k].pose);
    std::cout << "[localize] frame " << 2 * k + 1 << ": " << t * 1000 << " mm, " << r << " deg, inliers "
              << frames[k].inlier_share << ", RMSE " << frames[k].rmse << " m\n";
    EXPECT_FALSE(frames[k].lost);
    EXPECT_LT(t, 0.01) << "frame " << 2 * k + 1;  // measured 0.5-7 mm
    EXPECT_LT(r, 0.05) << "frame " << 2 * k + 1;
  }
}

// The even frames' map in 10 m tiles, those within 40 m resident: the odd
// frames land within millimetres, as against the whole map, with a part of
// it prepared (more as the drive goes on), and the same poses from every backend.
std::vector<LocalizedFrame> localizeOddFramesInTiles(const std::string& backend) {
  IterativeClosestPoint icp = planeIcp(backend);
  LocalizerOptions o;
  o.tile_range = 40;
  Localizer localizer(icp, std::make_shared<TiledCloud>(*evenFramesMap(), 10), drive().truth[1] * offset(0.7, 0.7, 5),
                      o);
  for (std::size_t i = 1; i < drive().truth.size(); i += 2) localizer.localize(drive().seq.readScan(i).points);
  return localizer.frames();
}

TEST(Localizer, ATiledMapLandsTheFramesWithPartOfItPrepared) {
  const auto frames = localizeOddFramesInTiles("cpu");
  ASSERT_EQ(frames.size(), 8u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Pose& truth = drive().truth[2 * k + 1];
    std::cout << "[localize] tiled, frame " << 2 * k + 1 << ": " << translationError(frames[k].pose, truth) * 1000
              << " mm, " << frames[k].map_points << " of " << evenFramesMap()->size() << " map points resident\n";
    EXPECT_FALSE(frames[k].lost);
    EXPECT_LT(translationError(frames[k].pose, truth), 0.01) << "frame " << 2 * k + 1;
    EXPECT_LT(frames[k].map_points, evenFramesMap()->size());
  }
  EXPECT_GT(frames.back().map_points, frames.front().map_points);  // tiles loaded as it moved
  for (const std::string& backend : test::runnableBackends()) {
    const auto other = localizeOddFramesInTiles(backend);
    for (std::size_t k = 0; k < frames.size(); ++k) EXPECT_EQ(other[k].pose, frames[k].pose) << backend << " " << k;
  }
}

// A world 1 km from the origin: a frame localized in tiles (registered in
// the resident tiles' frame, its covariance moved back into the map's) has
// the covariance the same frame has against the whole map, within 1 %.
TEST(Localizer, ATiledMapsCovarianceIsTheWholeMapsInTheMapsFrame) {
  Pose far = Pose::Identity();
  far.topRightCorner<3, 1>() = Eigen::Vector3d(800, -600, 20);
  const auto map = std::make_shared<const PointCloud>(transformed(*evenFramesMap(), far.cast<float>()));
  const PointCloud scan = drive().seq.readScan(3).points;
  const Pose start = far * drive().truth[3];
  IterativeClosestPoint a = planeIcp("cpu"), b = planeIcp("cpu");
  Localizer whole(a, map, start);
  LocalizerOptions o;
  o.tile_range = 1000;  // every tile resident: the same points as the whole map
  Localizer tiled(b, std::make_shared<TiledCloud>(*map, 10), start, o);
  const LocalizedFrame x = whole.localize(scan), y = tiled.localize(scan);
  ASSERT_FALSE(x.lost);
  ASSERT_FALSE(y.lost);
  ASSERT_TRUE(x.covariance.valid && y.covariance.valid);
  const Eigen::Matrix<double, 6, 6> d = x.covariance.matrix - y.covariance.matrix;
  EXPECT_LT(d.norm(), 0.01 * x.covariance.matrix.norm()) << x.covariance.matrix << "\nagainst the tiles'\n"
                                                         << y.covariance.matrix;
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(y.covariance.matrix(k, k), x.covariance.matrix(k, k), 0.01 * x.covariance.matrix(k, k)) << k;
}

TEST(Localizer, EveryBackendGivesTheSamePoses) {
  const auto cpu = localizeOddFrames("cpu", offset(0.7, 0.7, 5));
  for (const std::string& backend : test::runnableBackends()) {
    const auto other = localizeOddFrames(backend, offset(0.7, 0.7, 5));
    ASSERT_EQ(other.size(), cpu.size());
    for (std::size_t k = 0; k < cpu.size(); ++k) EXPECT_EQ(other[k].pose, cpu[k].pose) << backend << " frame " << k;
  }
}

// A scan turned 90 degrees about the sensor (as a street seen crosswise:
// its ground and some facades still near the map) does not land: lost, its
// pose the prediction; the next real scan lands again from the last good pose.
TEST(Localizer, AFrameThatDoesNotLandIsReportedLost) {
  IterativeClosestPoint icp = planeIcp("cpu");
  Localizer localizer(icp, evenFramesMap(), drive().truth[1]);
  EXPECT_FALSE(localizer.localize(drive().seq.readScan(1).points).lost);
  const PointCloud elsewhere = transformed(drive().seq.readScan(3).points, offset(0, 0, 90).cast<float>());
  const LocalizedFrame lost = localizer.localize(elsewhere);
  EXPECT_TRUE(lost.lost);
  std::cout << "[localize] crosswise scan: inliers " << lost.inlier_share << ", RMSE " << lost.rmse << " m\n";
  EXPECT_LT(lost.inlier_share, 0.95);
  const LocalizedFrame back = localizer.localize(drive().seq.readScan(5).points);
  EXPECT_FALSE(back.lost);
  EXPECT_LT(translationError(back.pose, drive().truth[5]), 0.01);
}

// The landing test's two criteria, one frame between each threshold and a
// loosened one (50 %, 3 m): a scan whose registration converges well but
// with over a quarter of its points beyond reach (a third more, 30 m up:
// 71 % near), and one with every point within reach but 0.34 m off (RMSE:
// each moved up to 0.6 m at random). Both are lost; the clean scan lands.
TEST(Localizer, AFrameLandsOnlyWithEnoughPointsNearTheMapAndASmallRmse) {
  IterativeClosestPoint icp = planeIcp("cpu");
  LocalizerOptions o;
  o.constant_velocity = false;  // each frame from the last good pose: the frames apart
  Localizer localizer(icp, evenFramesMap(), drive().truth[3], o);
  const PointCloud scan = drive().seq.readScan(3).points;
  PointCloud partly_off = scan;
  for (std::size_t i = 0; i < scan.size() / 3; ++i) partly_off.push_back(scan.point(i) + Eigen::Vector3f(0, 0, 30));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  PointCloud blurred;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    Eigen::Vector3f d(u(rng), u(rng), u(rng));
    while (d.norm() > 1) d = Eigen::Vector3f(u(rng), u(rng), u(rng));
    blurred.push_back(scan.point(i) + 0.6f * d);
  }
  const LocalizedFrame off = localizer.localize(partly_off);
  std::cout << "[landing] a quarter off: inliers " << off.inlier_share << ", RMSE " << off.rmse << " m\n";
  EXPECT_GT(off.inlier_share, 0.6);
  EXPECT_LT(off.inlier_share, 0.9);
  EXPECT_LT(off.rmse, 0.3);
  EXPECT_TRUE(off.lost) << "too few points near the map";
  const LocalizedFrame blur = localizer.localize(blurred);
  std::cout << "[landing] blurred: inliers " << blur.inlier_share << ", RMSE " << blur.rmse << " m\n";
  EXPECT_GT(blur.inlier_share, 0.9);
  EXPECT_GT(blur.rmse, 0.3);
  EXPECT_LT(blur.rmse, 1.0);
  EXPECT_TRUE(blur.lost) << "too far from the map";
  EXPECT_FALSE(localizer.localize(scan).lost);
}

// 5 m and 30 degrees off: the prediction does not land, the search finds it.
// 60 m off, beyond the search: reported lost, never a wrong pose.
TEST(Localizer, AWrongFirstPoseIsFoundOrReported) {
  const auto far = localizeOddFrames("cpu", offset(3.5, 3.5, 30));
  EXPECT_TRUE(far[0].recovered);
  for (std::size_t k = 0; k < far.size(); ++k) {
    EXPECT_FALSE(far[k].lost) << k;
    EXPECT_LT(translationError(far[k].pose, drive().truth[2 * k + 1]), 0.01) << k;
  }
  IterativeClosestPoint icp = planeIcp("cpu");
  Localizer localizer(icp, evenFramesMap(), drive().truth[1] * offset(60, 0, 0));
  const LocalizedFrame r = localizer.localize(drive().seq.readScan(1).points);
  EXPECT_TRUE(r.lost);
  EXPECT_FALSE(r.recovered);
}

// An organized sensor's scan: as many (0, 0, 0) no-returns as points, and a
// NaN row. Neither the map nor the source may take them for points: a map
// built from such scans holds none at a sensor position, and the odd frames
// land where the dense scans do, with the source taken as it is (no voxel
// grid to collapse the zeros into one point).
StampedScan withNoReturns(StampedScan scan) {
  const std::size_t n = scan.points.size();
  for (std::size_t i = 0; i < n; ++i) scan.points.push_back({0.0f, 0.0f, 0.0f});
  scan.points.push_back({NAN, NAN, NAN});
  return scan;
}

TEST(Localizer, AnOrganizedSensorsNoReturnsAreNotPoints) {
  Sequence organized = drive().seq;
  organized.reader = [](std::size_t i) { return withNoReturns(drive().seq.readScan(i)); };
  std::vector<std::size_t> even;
  for (std::size_t i = 0; i < drive().truth.size(); i += 2) even.push_back(i);
  auto map = std::make_shared<const PointCloud>(buildMap(organized, drive().truth, even, 0.1));
  EXPECT_EQ(map->size(), evenFramesMap()->size());
  IterativeClosestPoint icp = planeIcp("cpu");
  LocalizerOptions o;
  o.source_voxel = 0;
  Localizer localizer(icp, map, drive().truth[1] * offset(0.7, 0.7, 5), o);
  for (std::size_t i = 1; i < drive().truth.size(); i += 2) {
    const LocalizedFrame f = localizer.localize(organized.readScan(i).points);
    EXPECT_FALSE(f.lost) << "frame " << i << ": inliers " << f.inlier_share;
    EXPECT_LT(translationError(f.pose, drive().truth[i]), 0.01) << "frame " << i;
  }
}

TEST(Localizer, BadInputIsNamed) {
  IterativeClosestPoint icp = planeIcp("cpu");
  EXPECT_THROW(Localizer(icp, std::make_shared<const PointCloud>(), Pose::Identity()), std::invalid_argument);
  Localizer localizer(icp, evenFramesMap(), Pose::Identity());
  EXPECT_THROW(localizer.localize(PointCloud()), std::invalid_argument);
  EXPECT_THROW(buildMap(drive().seq, Trajectory(2, Pose::Identity()), {0, 5}, 0.1), std::invalid_argument);
}

// The verbs: fpps map, then fpps localize, as a user runs them.
TEST(Localizer, MapAndLocalizeCommands) {
  const std::string base = ::testing::TempDir() + "fpps_localize_cli_" + std::to_string(::getpid());
  const std::string seq = drive().seq.scans.front().substr(0, drive().seq.scans.front().rfind("/velodyne"));
  const auto map = test::runCli("map " + seq + " --poses " + seq + "/../../poses/00.txt --out " + base +
                                ".pcd --every 2 --voxel 0.1");
  ASSERT_EQ(map.status, 0) << map.err;
  EXPECT_NE(map.out.find("8 scans of 00"), std::string::npos) << map.out;
  writeKittiPoses(base + "_init.txt", {drive().truth[1] * offset(0.7, 0.7, 5)});
  const auto loc =
      test::runCli("localize " + seq + " --map " + base + ".pcd --init " + base +
                   "_init.txt --frames 1:15 --every 2 --poses " + base + "_poses.txt --csv " + base + ".csv");
  ASSERT_EQ(loc.status, 0) << loc.err;
  EXPECT_NE(loc.out.find("8 frames of 00"), std::string::npos) << loc.out;
  EXPECT_NE(loc.out.find("0 lost"), std::string::npos) << loc.out;
  const Trajectory poses = readKittiPoses(base + "_poses.txt");
  ASSERT_EQ(poses.size(), 8u);
  EXPECT_LT(translationError(poses.back(), drive().truth[15]), 0.005);
  for (const char* column : {"std_tx_m", "std_ty_m", "std_tz_m"}) {
    const auto sd = test::csvColumn(base + ".csv", column);  // each landed frame's uncertainty in the map
    ASSERT_EQ(sd.size(), 8u) << column;
    for (const std::string& v : sd) EXPECT_TRUE(std::stod(v) > 0 && std::stod(v) < 0.005) << column << " " << v;
  }
  const auto tiles = test::runCli("map " + seq + " --poses " + seq + "/../../poses/00.txt --out " + base +
                                  "_tiles --every 2 --voxel 0.1 --tile-size 10");
  ASSERT_EQ(tiles.status, 0) << tiles.err;
  EXPECT_NE(tiles.out.find(" tiles"), std::string::npos) << tiles.out;
  const auto tiled = test::runCli("localize " + seq + " --map " + base + "_tiles --tile-range 40 --init " + base +
                                  "_init.txt --frames 1:15 --every 2 --poses " + base + "_tiled.txt");
  ASSERT_EQ(tiled.status, 0) << tiled.err;
  EXPECT_NE(tiled.out.find("0 lost"), std::string::npos) << tiled.out;
  EXPECT_NE(tiled.out.find("resident at most"), std::string::npos) << tiled.out;
  const Trajectory tiled_poses = readKittiPoses(base + "_tiled.txt");
  ASSERT_EQ(tiled_poses.size(), 8u);
  EXPECT_LT(translationError(tiled_poses.back(), drive().truth[15]), 0.005);
  for (const std::string& verb : {"localize " + seq + " --map " + base + ".pcd --init " + base + "_init.txt",
                                  "map " + seq + " --poses " + seq + "/../../poses/00.txt --out " + base + "_x.pcd"}) {
    const auto beyond = test::runCli(verb + " --frames 200:300");  // the sequence has 16 frames
    EXPECT_EQ(beyond.status, 1) << verb;
    EXPECT_NE(beyond.err.find("frames 200 to 300 asked, sequence 00 has 16"), std::string::npos) << beyond.err;
  }
  const auto missing = test::runCli("localize " + seq + " --map " + base + "_none.pcd --init " + base + "_init.txt");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("_none.pcd"), std::string::npos) << missing.err;
}

// The landing test's two thresholds reach the command, and a lost frame is
// never dropped without a word: each is named on stderr, flagged in --csv,
// posed by the prediction in --poses (one line a frame), and the exit status
// is 1.
TEST(Localizer, TheCommandReportsEveryLostFrameAndKeepsItsLine) {
  const std::string base = ::testing::TempDir() + "fpps_localize_lost_" + std::to_string(::getpid());
  const std::string seq = drive().seq.scans.front().substr(0, drive().seq.scans.front().rfind("/velodyne"));
  ASSERT_EQ(test::runCli("map " + seq + " --poses " + seq + "/../../poses/00.txt --out " + base +
                         ".pcd --every 2 --voxel 0.1")
                .status,
            0);
  const Pose init = drive().truth[1];
  writeKittiPoses(base + "_init.txt", {init});
  auto localize = [&](const std::string& flags) {
    return test::runCli("localize " + seq + " --map " + base + ".pcd --init " + base +
                        "_init.txt --frames 1:15 --every 2 --poses " + base + "_poses.txt --csv " + base + ".csv " +
                        flags);
  };
  const auto landed = localize("--min-inlier-share 0.5 --max-rmse 3");
  EXPECT_EQ(landed.status, 0) << landed.err;
  EXPECT_NE(landed.out.find("8 frames of 00 against"), std::string::npos) << landed.out;
  EXPECT_NE(landed.out.find(", 0 lost"), std::string::npos) << landed.out;
  const auto strict_rmse = localize("--max-rmse 0.001");  // no scan fits the map that closely
  EXPECT_EQ(strict_rmse.status, 1);
  EXPECT_NE(strict_rmse.out.find(", 8 lost"), std::string::npos) << strict_rmse.out;
  for (std::size_t frame = 1; frame <= 15; frame += 2)
    EXPECT_NE(strict_rmse.err.find("frame " + std::to_string(frame) + " lost: "), std::string::npos) << frame;
  const Trajectory poses = readKittiPoses(base + "_poses.txt");
  ASSERT_EQ(poses.size(), 8u) << "a line for every frame, lost or not";
  for (const Pose& p : poses) EXPECT_LT(translationError(p, init), 1e-6) << "lost from the start: the first pose";
  const auto lost = test::csvColumn(base + ".csv", "lost");
  ASSERT_EQ(lost.size(), 8u);
  for (const std::string& v : lost) EXPECT_EQ(v, "1");
  const auto strict_share = localize("--min-inlier-share 0.9999");  // some points of every scan are off the map
  EXPECT_EQ(strict_share.status, 1);
  EXPECT_EQ(strict_share.out.find(", 0 lost"), std::string::npos) << strict_share.out;
}

// KITTI seq 07 (trustworthy ground truth): a map of frames 0, 2 and 4 at
// their true poses in `fpps map`'s voxels, frames 1 and 3 localized from a
// start 1 m and 5 degrees off. The default (4096 points spread over 1 m
// voxels, the landing test, the prediction) lands as near the truth as plain
// point-to-plane from the same start on every return of the scan (measured
// 0.41 and 1.06 cm against 0.47 and 1.08 cm).
TEST(Localizer, OnKittiSeq07TheDefaultIsAsAccurateAsPlainPointToPlaneOnEveryReturn) {
  const std::string dir = test::dataDir() + "/kitti/sequences/07";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  Trajectory truth;
  for (std::size_t i = 0; i < 5; ++i) truth.push_back(seq.groundTruthMotion(0, i));
  const auto map = std::make_shared<const PointCloud>(buildMap(seq, truth, {0, 2, 4}, kMapVoxel));
  const Pose start = offset(0.7, 0.7, 5);
  IterativeClosestPoint icp("cpu");
  icp.setSettings(IcpSettings::odometry());
  Localizer localizer(icp, map, truth[1] * start);
  double by_default = 0, plain = 0;
  for (std::size_t k : {1, 3}) {
    const LocalizedFrame f = localizer.localize(seq.readScan(k).points);
    IterativeClosestPoint every_return("cpu");
    every_return.setSettings(IcpSettings::odometry());
    every_return.setInputTarget(*map);
    every_return.setInputSource(sensorReturns(seq.readScan(k).points));
    every_return.setTransformationMatrix((truth[k] * start).cast<float>());
    const Pose alone = every_return.align().cast<double>();
    const double e = translationError(f.pose, truth[k]), e_plain = translationError(alone, truth[k]);
    std::cout << "[localize seq 07] frame " << k << ": " << e * 100 << " cm, plain point-to-plane " << e_plain * 100
              << " cm\n";
    EXPECT_FALSE(f.lost) << k;
    EXPECT_LT(e, 0.015) << k;
    EXPECT_LT(rotationAngleDeg(truth[k].inverse() * f.pose), 0.1) << k;
    by_default += e / 2, plain += e_plain / 2;
  }
  EXPECT_LE(by_default, plain);
}

}  // namespace
}  // namespace fpps
