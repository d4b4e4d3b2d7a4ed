// The synthetic sensors and places: each scan has its sensor's beams, field
// of view and layout, odometry on each stays within its measured bounds, and
// a bare corridor, where the scans barely fix the motion along it, is reported.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "cli_helpers.h"
#include "fpps/deskew.h"
#include "fpps/evaluation.h"
#include "fpps/io.h"
#include "fpps/odometry.h"
#include "fpps/synthetic_lidar.h"

namespace fpps {
namespace {

struct Beams {
  std::size_t rings = 0, zeros = 0;
  double highest = -90, lowest = 90;  // degrees
};

// Elevations of the returns, binned to a tenth of a degree (the range noise
// moves a return's elevation by far less), and the (0, 0, 0) points.
Beams beamsOf(const PointCloud& scan) {
  Beams b;
  std::set<long> bins;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f p = scan.point(i);
    if (p.isZero()) {
      ++b.zeros;
      continue;
    }
    const double el = std::atan2(double(p.z()), std::hypot(double(p.x()), double(p.y()))) * 180 / M_PI;
    bins.insert(std::lround(el * 10));
    b.highest = std::max(b.highest, el), b.lowest = std::min(b.lowest, el);
  }
  for (auto it = bins.begin(); it != bins.end(); ++it)  // neighbouring bins are one ring
    b.rings += std::next(it) == bins.end() || *std::next(it) - *it > 1;
  return b;
}

// The first scan `fpps synth --sensor NAME` writes, read back from its file.
PointCloud firstScan(const std::string& sensor) {
  const std::string root = ::testing::TempDir() + "fpps_first_scan_" + sensor;
  std::system(("rm -rf " + root).c_str());
  const auto r = test::runCli("synth --out " + root + " --frames 1 --sensor " + sensor);
  EXPECT_EQ(r.status, 0) << r.err;
  return readCloud(root + "/sequences/00/velodyne/000000.bin");
}

// Counted from the files `fpps synth` writes, as a user would read them.
TEST(SyntheticSensors, EachScanHasItsSensorsBeamsFieldOfViewAndLayout) {
  const Beams hdl = beamsOf(firstScan("hdl64"));
  EXPECT_EQ(hdl.rings, 64u);
  EXPECT_NEAR(hdl.highest, 2.0, 0.1);
  EXPECT_NEAR(hdl.lowest, -24.9, 0.1);
  EXPECT_EQ(hdl.zeros, 0u);
  const Beams vlp = beamsOf(firstScan("vlp16"));
  EXPECT_EQ(vlp.rings, 16u);
  EXPECT_NEAR(vlp.highest, 15.0, 0.1);
  EXPECT_NEAR(vlp.lowest, -15.0, 0.1);
  const PointCloud os = firstScan("os128");
  EXPECT_EQ(os.size(), 128u * 1024u);  // organized: a point for every ray
  const Beams ouster = beamsOf(os);
  EXPECT_EQ(ouster.rings, 128u);
  EXPECT_NEAR(ouster.highest, 22.5, 0.1);
  EXPECT_NEAR(ouster.lowest, -22.5, 0.1);
  EXPECT_GT(ouster.zeros, 5000u);  // the sky and the dropouts
  // Rows by beam: the first row is the highest beam, the last the lowest.
  for (std::size_t a = 0; a < 1024; ++a) {
    const Eigen::Vector3f top = os.point(a), bottom = os.point(127 * 1024 + a);
    if (!top.isZero()) {
      EXPECT_GT(top.z() / top.head<2>().norm(), 0.35f) << a;
    }
    if (!bottom.isZero()) {
      EXPECT_LT(bottom.z() / bottom.head<2>().norm(), -0.35f) << a;
    }
  }
}

// A Livox Avia-like rosette, counted from the files `fpps synth` writes:
// its field of view, about 5000 rays a scan, no rings, and a pattern that
// goes on from scan to scan rather than repeating.
TEST(SyntheticSensors, TheRosetteIsANarrowNonRepetitiveFieldWithoutRings) {
  const std::string root = ::testing::TempDir() + "fpps_rosette_layout";
  std::system(("rm -rf " + root).c_str());
  ASSERT_EQ(test::runCli("synth --out " + root + " --frames 2 --sensor rosette").status, 0);
  const PointCloud a = readCloud(root + "/sequences/00/velodyne/000000.bin");
  const PointCloud b = readCloud(root + "/sequences/00/velodyne/000001.bin");
  for (const PointCloud* scan : {&a, &b}) {
    EXPECT_LE(scan->size(), 5000u);
    EXPECT_GT(scan->size(), 2500u);  // the sky returns nothing
    double left = 0, right = 0;
    for (std::size_t i = 0; i < scan->size(); ++i) {
      const Eigen::Vector3f p = scan->point(i);
      const double az = std::atan2(double(p.y()), double(p.x())) * 180 / M_PI;
      EXPECT_GT(p.x(), 0.0f) << "looks forward";
      left = std::max(left, az), right = std::min(right, az);
    }
    EXPECT_NEAR(left - right, 70.4, 1.5);
    const Beams rows = beamsOf(*scan);
    EXPECT_NEAR(rows.lowest, -38.6, 1.0);
    EXPECT_LT(rows.highest, 38.6 + 0.1);
    std::set<long> elevations;  // a tenth of a degree each: a ring sensor fills one or two per beam
    for (std::size_t i = 0; i < scan->size(); ++i) {
      const Eigen::Vector3f p = scan->point(i);
      elevations.insert(std::lround(std::atan2(double(p.z()), double(p.head<2>().norm())) * 1800 / M_PI));
    }
    EXPECT_GT(elevations.size(), 400u) << "elevations fill the field: no rings";
  }
  EXPECT_NE(a.point(0), b.point(0)) << "the next scan goes on along the rosette";
}

// The narrow-field sensor swung +-4 degrees a frame (constant velocity
// mispredicts each step by 16 degrees): the default follows it (measured
// 4.8 cm ATE), constant velocity straight into a 1 m threshold does not
// (17 m); GICP with the same routes ends under half as far off as without them (0.79 m, 3.5 m).
TEST(SyntheticOdometry, ASwungNarrowFieldSensorIsFollowed) {
  const std::string root = ::testing::TempDir() + "fpps_rosette_swung";
  std::system(("rm -rf " + root).c_str());
  ASSERT_EQ(test::runCli("synth --out " + root + " --frames 12 --sensor rosette --seed 1 --heading-swing 4").status, 0);
  const std::string ate = "absolute trajectory error (RMSE) ";
  auto run = [&](const std::string& flags) {
    const auto r = test::runCli("odometry " + root + "/sequences/00 " + flags);
    EXPECT_EQ(r.status, 0) << flags << ": " << r.err;
    return test::numberAfter(r.out, ate);
  };
  const double default_ate = run(""), straight = run("--coarse-to-fine off");
  EXPECT_GE(default_ate, 0.0);
  EXPECT_LT(default_ate, 0.1);
  EXPECT_GT(straight, 1.0);
  const double gicp = run("--method gicp"), gicp_straight = run("--method gicp --coarse-to-fine off");
  EXPECT_GE(gicp, 0.0);
  EXPECT_LT(gicp, 0.5 * gicp_straight);
}

struct Measured {
  std::string sensor, scene;
  double ate_m, drift_percent;  // bounds: measured (20 frames, seed 2) and a margin
};

class SyntheticOdometry : public ::testing::TestWithParam<Measured> {};

TEST_P(SyntheticOdometry, StaysWithinItsMeasuredBounds) {
  const Measured m = GetParam();
  const std::string root = ::testing::TempDir() + "fpps_sensor_" + m.sensor + "_" + m.scene;
  std::system(("rm -rf " + root).c_str());
  ASSERT_EQ(
      test::runCli("synth --out " + root + " --frames 20 --seed 2 --sensor " + m.sensor + " --scene " + m.scene).status,
      0);
  const auto r = test::runCli("odometry " + root + "/sequences/00");
  ASSERT_EQ(r.status, 0) << r.err;
  const double ate = test::numberAfter(r.out, "absolute trajectory error (RMSE) ");
  const double drift = test::numberAfter(r.out, "10-50 m: translation ");
  ASSERT_GE(ate, 0) << r.out;
  EXPECT_LT(ate, m.ate_m) << r.out;
  EXPECT_LT(drift, m.drift_percent) << r.out;
  EXPECT_EQ(r.err.find("weakly constrained"), std::string::npos) << r.err;
}

// Measured: hdl64 0.98 cm / 0.094 %, vlp16 2.89 cm / 0.18 %, os128 0.73 cm / 0.055 %.
INSTANTIATE_TEST_SUITE_P(Sensors, SyntheticOdometry,
                         ::testing::Values(Measured{"hdl64", "street", 0.015, 0.15},
                                           Measured{"vlp16", "street", 0.04, 0.25},
                                           Measured{"os128", "street", 0.012, 0.09}),
                         [](const auto& info) { return info.param.sensor; });

TEST(SyntheticOdometry, ABareCorridorIsReportedAsWeaklyConstrainedAlongIt) {
  const std::string root = ::testing::TempDir() + "fpps_corridor";
  std::system(("rm -rf " + root).c_str());
  ASSERT_EQ(test::runCli("synth --out " + root + " --frames 20 --seed 2 --scene corridor").status, 0);
  const auto r = test::runCli("odometry " + root + "/sequences/00 --csv " + root + "/frames.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("19 of 19 frames weakly constrained"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("weakly constrained frames: 1-19\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("of the translations translation along x"), std::string::npos) << r.err;
  EXPECT_NE(test::slurp(root + "/frames.csv").find(",translation along x"), std::string::npos);
}

}  // namespace
}  // namespace fpps

namespace fpps {
namespace {

TEST(SyntheticOdometry, MissingReturnsAreNotPoints) {
  SyntheticLidarOptions o;
  o.frames = 4;
  const SyntheticSequence s = simulateLidarSequence(o);
  IterativeClosestPoint a("cpu"), b("cpu");
  a.setMethod(Method::PointToPlane), b.setMethod(Method::PointToPlane);
  Odometry plain(a), organized(b);
  for (const PointCloud& scan : s.scans) {
    PointCloud holes;  // the scan with a (0, 0, 0) and a NaN return after every 10th point
    for (std::size_t i = 0; i < scan.size(); ++i) {
      holes.push_back(scan.point(i));
      if (i % 10 == 0) holes.push_back(0, 0, 0), holes.push_back(NAN, NAN, NAN);
    }
    EXPECT_EQ(plain.registerFrame(scan), organized.registerFrame(holes));
  }
}

}  // namespace
}  // namespace fpps

namespace fpps {
namespace {

// Where each point of a scan taken while moving belongs in its frame's
// mid-sweep pose: moved by the fraction of the sweep's motion its capture
// time (0 to 0.1 s) says, the simulation's own model of the sweep.
PointCloud whereItBelongs(const PointCloud& scan, const std::vector<float>& times, const Pose& motion) {
  const Eigen::AngleAxisd turn(Eigen::Matrix3d(motion.topLeftCorner<3, 3>()));
  PointCloud out;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const double s = double(times[i]) / 0.1 - 0.5;
    out.push_back((Eigen::AngleAxisd(s * turn.angle(), turn.axis()) * scan.point(i).cast<double>() +
                   s * motion.topRightCorner<3, 1>())
                      .cast<float>());
  }
  return out;
}

double meanDistance(const PointCloud& a, const PointCloud& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += double((a.point(i) - b.point(i)).norm());
  return sum / double(a.size());
}

TEST(SyntheticOdometry, CaptureTimesDeskewAMovingSweepAtLeastAsWellAsAzimuth) {
  for (const double start : {180.0, 90.0}) {  // KITTI's sweep (azimuth times hold), one that starts to the left
    SyntheticLidarOptions o;
    o.frames = 4;
    o.seed = 3;
    o.sweep_start_deg = start;
    o.moving_sweep = true;
    const SyntheticSequence s = simulateLidarSequence(o);
    ASSERT_EQ(s.times.size(), s.scans.size());
    for (std::size_t f = 1; f < s.scans.size(); ++f) {
      const PointCloud& scan = s.scans[f];
      ASSERT_EQ(s.times[f].size(), scan.size());
      const Pose motion = s.velodyne_poses[f - 1].inverse() * s.velodyne_poses[f];
      const PointCloud truth = whereItBelongs(scan, s.times[f], motion);
      const double raw = meanDistance(scan, truth),
                   by_time = meanDistance(deskew(scan, captureTimes(scan, s.times[f], {}), motion), truth),
                   by_azimuth = meanDistance(deskew(scan, azimuthTimes(scan), motion), truth);
      EXPECT_GT(raw, 0.05) << "the sweep moves: " << start;
      EXPECT_LT(by_time, 1e-3) << start << ", frame " << f;
      EXPECT_LE(by_time, by_azimuth + 1e-4) << start << ", frame " << f;
      if (start == 90) {
        EXPECT_GT(by_azimuth, 0.05) << "azimuth's seam in the wrong place, frame " << f;
      }
      // The times are the rays' own: a quarter turn later than KITTI's sweep when it starts to the left.
      const std::vector<float> azimuth = azimuthTimes(scan);
      std::size_t off = 0;
      for (std::size_t i = 0; i < scan.size(); ++i) {
        const double expected = std::fmod(double(azimuth[i]) + (start == 90 ? 0.75 : 0.0), 1.0);
        const double gap = std::fabs(double(s.times[f][i]) / 0.1 - expected);
        off += std::min(gap, 1 - gap) > 1e-4;
      }
      EXPECT_EQ(off, 0u) << start << ", frame " << f;
    }
  }
}

// Deskew end to end: odometry over a sweep that moves while it turns (a
// quarter turn from KITTI's start, so azimuth's seam is in the wrong place;
// the true motion as the prior, which the deskew follows), deskewed by the
// points' capture times, ends under half as far off as not deskewed and
// nearer than deskewed by azimuth (measured 0.13, 0.29 and 0.16 m; the
// deskew handed the inverse motion: 0.24 m, and fails).
TEST(SyntheticOdometry, DeskewByCaptureTimesHalvesTheTrajectoryError) {
  SyntheticLidarOptions o;
  o.frames = 12;
  o.seed = 3;
  o.sweep_start_deg = 90;
  o.moving_sweep = true;
  o.heading_swing_deg = 1;  // +-2 degree turns within a sweep, where the seam's place matters
  const SyntheticSequence s = simulateLidarSequence(o);
  auto ate = [&](bool deskew, bool with_times) {
    IterativeClosestPoint icp("cpu");
    icp.setSettings(IcpSettings::odometry());
    OdometryOptions options;
    options.deskew = deskew;
    Odometry odometry(icp, options);
    for (std::size_t f = 0; f < s.scans.size(); ++f) {
      std::optional<Pose> prior;
      if (f > 0) prior = Pose(s.velodyne_poses[f - 1].inverse() * s.velodyne_poses[f]);
      odometry.registerFrame(s.scans[f], with_times ? s.times[f] : std::vector<float>{}, prior);
    }
    return absoluteTrajectoryError(odometry.poses(), s.velodyne_poses);
  };
  const double by_time = ate(true, true), off = ate(false, false), by_azimuth = ate(true, false);
  std::cout << "[deskew] ATE: capture times " << by_time << " m, off " << off << " m, azimuth " << by_azimuth << " m\n";
  EXPECT_LT(by_time, 0.5 * off);
  EXPECT_LT(by_time, by_azimuth);
}

// `fpps synth --moving-sweep` writes each scan as a .pcd with its points'
// capture times: read back, they are the simulator's points and times (from
// the scan's earliest), and `fpps odometry --deskew on` deskews by them.
TEST(SyntheticOdometry, AMovingSweepsFilesCarryItsCaptureTimes) {
  const std::string root = ::testing::TempDir() + "fpps_moving_sweep";
  std::system(("rm -rf " + root).c_str());
  const std::string flags = " --frames 12 --seed 3 --moving-sweep --sweep-start 90 --heading-swing 1";
  ASSERT_EQ(test::runCli("synth --out " + root + flags).status, 0);
  SyntheticLidarOptions o;
  o.frames = 12;
  o.seed = 3;
  o.sweep_start_deg = 90;
  o.moving_sweep = true;
  o.heading_swing_deg = 1;
  const SyntheticSequence s = simulateLidarSequence(o);
  const Sequence seq = readSequence(root + "/sequences/00");
  ASSERT_EQ(seq.scans.size(), 12u);
  for (std::size_t f = 0; f < seq.scans.size(); ++f) {
    const StampedScan scan = seq.readScan(f);
    ASSERT_EQ(scan.points.size(), s.scans[f].size()) << f;
    ASSERT_EQ(scan.times.size(), s.times[f].size()) << f;
    EXPECT_EQ(0, std::memcmp(scan.points.data(), s.scans[f].data(), 4 * sizeof(float) * s.scans[f].size())) << f;
    const float earliest = *std::min_element(s.times[f].begin(), s.times[f].end());
    for (std::size_t i = 0; i < scan.times.size(); ++i)
      ASSERT_NEAR(scan.times[i], s.times[f][i] - earliest, 1e-6) << "frame " << f << ", point " << i;
  }
  const std::string odometry = "odometry " + root + "/sequences/00 --prior " + root + "/poses/00.txt --deskew ";
  const auto on = test::runCli(odometry + "on"), off = test::runCli(odometry + "off");
  ASSERT_EQ(on.status, 0) << on.err;
  const std::string ate = "absolute trajectory error (RMSE) ";
  const double by_time = test::numberAfter(on.out, ate), without = test::numberAfter(off.out, ate);
  std::cout << "[moving sweep files] ATE deskewed " << by_time << " m, not " << without << " m\n";
  EXPECT_LT(by_time, 0.5 * without);
  EXPECT_GE(by_time, 0.0);
}
}  // namespace
}  // namespace fpps

namespace fpps {
namespace {

// FNV-1a over raw bytes: a value that changes with any bit.
std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = 1469598103934665603ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// fpps's outputs are the same bits on every x86-64 CPU (no code chosen by CPU
// features changes a result): a hash of a synthetic sequence and of the
// answers of each method on it, pinned. Measured on a Zen 5 (AVX-512) and the
// same under valgrind's AVX2 CPU; a differing CPU breaks the bit-identity promise.
TEST(BitIdentity, TheSyntheticScansAndAnswersAreTheSameBitsOnEveryCpu) {
  SyntheticLidarOptions o;
  o.frames = 3;
  o.sensor = SyntheticSensor::Vlp16;
  const SyntheticSequence s = simulateLidarSequence(o);
  std::uint64_t scans = 1469598103934665603ull;
  for (const PointCloud& scan : s.scans) scans = fnv1a(scan.data(), 4 * sizeof(float) * scan.size(), scans);
  EXPECT_EQ(scans, 0x75c0593b3647c47full) << std::hex << scans;
  std::uint64_t answers = 1469598103934665603ull;
  for (Method m : {Method::PointToPoint, Method::PointToPlane, Method::Gicp}) {
    IterativeClosestPoint icp("cpu");
    icp.setSettings(IcpSettings::odometry());
    icp.setMethod(m);
    icp.setInputTarget(s.scans[0]);
    icp.setInputSource(s.scans[1]);
    const Eigen::Matrix4f T = icp.align();
    answers = fnv1a(T.data(), sizeof(float) * 16, answers);
  }
  EXPECT_EQ(answers, 0xf8ada2f287e51178ull) << std::hex << answers;
}

}  // namespace
}  // namespace fpps
