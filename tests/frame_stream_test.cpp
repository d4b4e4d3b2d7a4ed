// The frame stream the Python package's fpps command writes from recordings.
#include "fpps/frame_stream.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "fpps/deskew.h"
#include "fpps/io.h"
#include "fpps/odometry.h"
#include "test_data.h"

namespace fpps {
namespace {

template <typename T>
void append(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string header(std::uint64_t frames, const std::string& name = "rec.bag") {
  std::string s = "FPPSFS01";
  append(s, frames);
  append(s, std::uint32_t(name.size()));
  return s + name;
}

std::string frame(std::int64_t stamp, const PointCloud& c, const std::vector<float>& times = {}) {
  std::string s;
  append(s, stamp);
  append(s, std::uint64_t(c.size()));
  append(s, std::uint32_t(times.empty() ? 0 : 1));
  append(s, std::uint32_t(0));
  for (std::size_t i = 0; i < c.size(); ++i)
    for (int k = 0; k < 3; ++k) append(s, c.point(i)[k]);
  for (float t : times) append(s, t);
  return s;
}

// A FILE* over the bytes, closed with the holder.
struct Stream {
  explicit Stream(std::string b) : bytes(std::move(b)), file(fmemopen(bytes.data(), bytes.size(), "rb")) {}
  ~Stream() { std::fclose(file); }
  std::string bytes;
  std::FILE* file;
};

PointCloud cloud(float offset, std::size_t n = 3) {
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.push_back(offset + float(i), 2.0f * float(i), -1.5f);
  return c;
}

void expectSame(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), 4 * sizeof(float) * a.size()), 0);
}

TEST(FrameStream, ReadsNameStampsPointsAndTimes) {
  Stream in(header(2, "drive.mcap") + frame(7, cloud(1)) + frame(-9, cloud(5, 2), {0.25f, 0.5f}));
  const Sequence s = readFrameStream(in.file, "standard input");
  EXPECT_EQ(s.name, "drive.mcap");
  ASSERT_EQ(s.scans.size(), 2u);
  const StampedScan a = s.readScan(0), b = s.readScan(1);
  EXPECT_EQ(a.stamp_ns.value(), 7);
  EXPECT_EQ(b.stamp_ns.value(), -9);
  expectSame(a.points, cloud(1));
  expectSame(b.points, cloud(5, 2));
  EXPECT_TRUE(a.times.empty());
  EXPECT_EQ(b.times, (std::vector<float>{0.25f, 0.5f}));
}

TEST(FrameStream, SkipsForwardButNotBack) {
  Stream in(header(3) + frame(1, cloud(1)) + frame(2, cloud(2)) + frame(3, cloud(3)));
  const Sequence s = readFrameStream(in.file, "in");
  EXPECT_EQ(s.readScan(2).stamp_ns.value(), 3);
  EXPECT_THROW(s.readScan(1), IoError);
}

void expectRefused(const std::string& bytes, const std::string& words) {
  Stream in(bytes);
  try {
    const Sequence s = readFrameStream(in.file, "standard input");
    for (std::size_t i = 0; i < s.scans.size(); ++i) s.readScan(i);
    ADD_FAILURE() << "accepted: " << words;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("standard input"), std::string::npos) << e.what();
  }
}

TEST(FrameStream, MalformedStreamsAreRefusedByName) {
  expectRefused("FPPSXX01" + header(1).substr(8), "not an fpps frame stream");
  expectRefused("FPP", "not an fpps frame stream");
  expectRefused("FPPSFS01\1", "ends early in its header");
  expectRefused(header(1, "long name").substr(0, 23), "ends early in its header");
  const std::string two = header(2) + frame(1, cloud(1)) + frame(2, cloud(2));
  expectRefused(two.substr(0, two.size() - 5), "ends early in the points of frame 1 of 2");
  expectRefused(header(3) + frame(1, cloud(1)), "ends early in the head of frame 1 of 3");
  expectRefused(header(std::uint64_t(1) << 40), "over the 4194304 one stream may hold");
  std::string flags = header(1) + frame(1, cloud(1));
  flags[header(1).size() + 16] = 4;  // an unknown flag
  expectRefused(flags, "corrupt head");
  std::string huge = header(1) + frame(1, cloud(1));
  huge[header(1).size() + 15] = 1;  // 2^56 points
  expectRefused(huge, "corrupt head");
  std::string lying = header(1) + frame(1, cloud(1));
  lying[header(1).size() + 10] = 1;  // 65539 points announced, 3 present
  expectRefused(lying, "ends early in the points of frame 0");
}

TEST(FrameStream, OdometryOverAStreamEqualsTheFolder) {
  const std::string dir = test::dataDir() + "/kitti_raw_0005/sequences/00";
  if (!test::exists(dir)) {
    if (test::dataRequired()) FAIL() << "test data missing: " << dir;
    GTEST_SKIP() << "test data missing: " << dir;
  }
  Sequence folder = readSequence(dir);
  std::string bytes = header(4);
  for (std::size_t i = 0; i < 4; ++i) bytes += frame(std::int64_t(i) * 100000000, readCloud(folder.scans[i]));
  Stream in(bytes);
  const Sequence stream = readFrameStream(in.file, "in");
  OdometryOptions o;
  o.last = 3;  // times.txt's 10 Hz and the stream's stamps: the same steady rate, the same prediction
  IterativeClosestPoint a("cpu"), b("cpu");
  const OdometryResult x = runOdometry(folder, a, o), y = runOdometry(stream, b, o);
  ASSERT_EQ(x.velodyne_poses.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(x.velodyne_poses[i], y.velodyne_poses[i]) << i;
  ASSERT_EQ(y.times.size(), 4u);  // the stamps, in seconds
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(y.times[i], 0.1 * double(i), 1e-12);
  EXPECT_EQ(x.times.size(), 4u);  // times.txt's
}

TEST(Deskew, CaptureTimesSpanTheSweepFromTheGivenTimes) {
  PointCloud scan = cloud(1, 4);
  const std::vector<float> times = {5.0f, 5.1f, 5.05f, 5.025f};
  const std::vector<float> t = captureTimes(scan, times, {});
  EXPECT_FLOAT_EQ(t[0], 0.0f);
  EXPECT_FLOAT_EQ(t[1], 1.0f);
  EXPECT_NEAR(t[2], 0.5f, 1e-5);
  EXPECT_NEAR(t[3], 0.25f, 1e-5);
  // Of a scan's finite points (indices kept), and by azimuth without times.
  const std::vector<float> kept = captureTimes(cloud(1, 2), times, {1, 3});
  EXPECT_FLOAT_EQ(kept[0], 1.0f);
  EXPECT_FLOAT_EQ(kept[1], 0.0f);
  EXPECT_EQ(captureTimes(scan, {}, {}), azimuthTimes(scan));
}

TEST(Deskew, OdometryRefusesTimesOfAnotherScan) {
  IterativeClosestPoint icp("cpu");
  Odometry odometry(icp);
  EXPECT_THROW(odometry.registerFrame(cloud(1, 4), {0.0f, 1.0f}), std::invalid_argument);
}

}  // namespace
}  // namespace fpps
