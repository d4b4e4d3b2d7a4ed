#include "fpps/io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "fpps/sequence.h"
#include "test_data.h"

namespace fpps {
namespace {

std::string tempPath(const std::string& name) {
  return ::testing::TempDir() + "fpps_io_" + name;
}

PointCloud threePoints() {
  return PointCloud({{1.5f, -2.25f, 3.0f}, {0, 0, 0}, {-80.125f, 40.5f, -1.75f}});
}

void expectSame(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a.point(i), b.point(i)) << "point " << i;
}

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string floats(std::initializer_list<float> v) {
  std::string s(v.size() * 4, '\0');
  std::memcpy(s.data(), v.begin(), s.size());
  return s;
}

void expectIoError(const std::string& bytes, PointCloud (*parse)(const std::string&, const std::string&),
                   const std::string& words) {
  try {
    parse(bytes, "test-file");
    FAIL() << "expected an IoError mentioning '" << words << "'";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test-file"), std::string::npos) << e.what();
  }
}

TEST(Io, RoundTripsEveryWritableFormat) {
  for (const char* ext : {"bin", "pcd", "ply"}) {
    const std::string path = tempPath(std::string("roundtrip.") + ext);
    writeCloud(path, threePoints());
    expectSame(readCloud(path), threePoints());
  }
}

TEST(Io, KittiBinReadsXyzAndRejectsTruncatedFiles) {
  const PointCloud c = parseKittiBin(floats({1, 2, 3, 0.5f, 4, 5, 6, 0.25f}), "scan");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.point(1), Eigen::Vector3f(4, 5, 6));
  expectIoError(floats({1, 2, 3, 0.5f}).substr(0, 15), parseKittiBin, "not a multiple of 16");
}

TEST(Io, RealKittiScanHasKittiStatistics) {
  const std::string path = test::kittiScan("07", 0);
  FPPS_REQUIRE_FILE(path);
  const PointCloud c = readCloud(path);
  EXPECT_GT(c.size(), 100000u);
  EXPECT_EQ(c.countNonFinite(), 0u);
}

TEST(Io, ReadsPclBunnyAsciiPcd) {
  const std::string path = test::dataDir() + "/pcl/bun0.pcd";
  FPPS_REQUIRE_FILE(path);
  EXPECT_EQ(readCloud(path).size(), 397u);
}

const std::string kPcdHeader =
    "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
    "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n";

TEST(Io, PcdAsciiWithNanAndExtraFields) {
  const PointCloud c = parsePcd(kPcdHeader + "DATA ascii\n1 2 3 9\nnan nan nan 0\n", "t");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.point(0), Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(c.countNonFinite(), 1u);
}

TEST(Io, PcdNormalFieldsAreReadAsUserNormals) {
  const std::string header =
      "FIELDS x y z normal_x normal_y normal_z curvature\nSIZE 4 4 4 4 4 4 4\nTYPE F F F F F F F\n"
      "COUNT 1 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n";
  for (const std::string& data : {std::string("DATA ascii\n1 2 3 0 0 1 0\n4 5 6 nan nan nan 0\n"),
                                  "DATA binary\n" + floats({1, 2, 3, 0, 0, 1, 0, 4, 5, 6, NAN, NAN, NAN, 0})}) {
    const std::vector<Eigen::Vector3f> n = parsePcdNormals(header + data, "t");
    ASSERT_EQ(n.size(), 2u);
    EXPECT_EQ(n[0], Eigen::Vector3f(0, 0, 1));
    EXPECT_TRUE(std::isnan(n[1].x())) << "PCL's missing normal stays NaN (ICP skips it)";
    EXPECT_EQ(parsePcd(header + data, "t").point(1), Eigen::Vector3f(4, 5, 6));
  }
  try {
    parsePcdNormals(kPcdHeader + "DATA ascii\n1 2 3 9\n", "plain.pcd");
    FAIL() << "no normal fields";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("normal_x"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readNormals("cloud.ply"), IoError);
}

TEST(Io, PcdBinaryCompressedDecodesLzfColumns) {
  // Field-major columns x x y y z z i i, stored as LZF literal runs.
  const std::string raw = floats({1, 4, 2, 5, 3, 6, 0, 0});
  std::string lzf;
  lzf += char(31);
  lzf += raw.substr(0, 32);
  const std::uint32_t sizes[2] = {std::uint32_t(lzf.size()), std::uint32_t(raw.size())};
  std::string words(8, '\0');
  std::memcpy(words.data(), sizes, 8);
  const PointCloud c = parsePcd(kPcdHeader + "DATA binary_compressed\n" + words + lzf, "t");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.point(0), Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(c.point(1), Eigen::Vector3f(4, 5, 6));

  std::string corrupt = words;
  const std::uint32_t too_long = 1u << 30;
  std::memcpy(corrupt.data(), &too_long, 4);
  expectIoError(kPcdHeader + "DATA binary_compressed\n" + corrupt + lzf, parsePcd, "exceeds the file");
  std::string bad_ref = std::string(1, char(0xE0)) + char(0x10);  // back-reference before any output
  std::string w2 = words;
  const std::uint32_t s2[2] = {2, std::uint32_t(raw.size())};
  std::memcpy(w2.data(), s2, 8);
  expectIoError(kPcdHeader + "DATA binary_compressed\n" + w2 + bad_ref, parsePcd, "corrupt");
}

TEST(Io, PcdCaptureTimesInTheirUsualNamesTypesAndUnits) {
  const std::string head = "VERSION 0.7\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n";
  // Velodyne's float32 seconds from the sweep's start, ascii.
  const std::string velodyne =
      "FIELDS x y z time\nSIZE 4 4 4 4\nTYPE F F F F\n" + head + "DATA ascii\n1 2 3 0.02\n4 5 6 0.07\n7 8 9 0.05\n";
  EXPECT_EQ(parsePcd(velodyne, "v").size(), 3u);
  const std::vector<float> v = parsePcdTimes(velodyne, "v");
  ASSERT_EQ(v.size(), 3u);
  EXPECT_FLOAT_EQ(v[0], 0.0f);
  EXPECT_NEAR(v[1], 0.05f, 1e-7);
  EXPECT_NEAR(v[2], 0.03f, 1e-7);
  // Ouster's uint32 nanoseconds, binary, after the points.
  std::string ouster = "FIELDS x y z t\nSIZE 4 4 4 4\nTYPE F F F U\n" + head + "DATA binary\n";
  for (std::uint32_t k = 0; k < 3; ++k) {
    ouster += floats({float(k), 1, 2});
    const std::uint32_t ns = 1000000u + 25000000u * k;
    ouster.append(reinterpret_cast<const char*>(&ns), 4);
  }
  const std::vector<float> o = parsePcdTimes(ouster, "o");
  ASSERT_EQ(o.size(), 3u);
  EXPECT_NEAR(o[2], 0.05f, 1e-7);
  // Absolute float64 seconds (Hesai): relative, at microsecond precision.
  std::string hesai = "FIELDS x y z timestamp\nSIZE 4 4 4 8\nTYPE F F F F\n" + head + "DATA binary\n";
  for (int k = 0; k < 3; ++k) {
    hesai += floats({float(k), 1, 2});
    const double t = 1.7e9 + 0.000123 * k;
    hesai.append(reinterpret_cast<const char*>(&t), 8);
  }
  const std::vector<float> a = parsePcdTimes(hesai, "h");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_NEAR(a[1], 0.000123f, 1e-7);
  EXPECT_TRUE(parsePcdTimes(kPcdHeader + "DATA ascii\n1 2 3 0\n4 5 6 0\n", "none").empty());
  try {
    parsePcdTimes(
        "FIELDS x y z time\nSIZE 4 4 4 4\nTYPE F F F F\n" + head + "DATA ascii\n1 2 3 0\n1 2 3 nan\n1 2 3 0\n",
        "bad.pcd");
    ADD_FAILURE() << "a NaN time was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.pcd: PCD field 'time' holds a non-finite time"), std::string::npos)
        << e.what();
  }
}

TEST(Io, APcdSequenceHandsItsTimesToOdometry) {
  const std::string dir = tempPath("pcd_seq");
  std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
  writeFile(dir + "/000000.pcd",
            "FIELDS x y z time\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n"
            "DATA ascii\n1 2 3 0.01\n4 5 6 0.09\n");
  writeFile(dir + "/000001.pcd",
            "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  const Sequence s = readSequence(dir);
  const StampedScan with = s.readScan(0), without = s.readScan(1);
  EXPECT_EQ(with.times, (std::vector<float>{0.0f, 0.08f}));
  EXPECT_EQ(with.points.size(), 2u);
  EXPECT_TRUE(without.times.empty());
}

TEST(Io, MalformedPcdFilesGiveClearErrors) {
  expectIoError("VERSION 0.7\nFIELDS x y z\n", parsePcd, "no DATA");
  expectIoError(kPcdHeader + "DATA binary\n" + floats({1, 2, 3, 4}), parsePcd, "truncated");
  expectIoError(kPcdHeader + "DATA ascii\n1 2 3 4\n", parsePcd, "truncated");
  expectIoError(kPcdHeader + "DATA ascii\n1 2 3\n4 5 6 7\n", parsePcd, "values");
  expectIoError(kPcdHeader + "DATA ascii\n1 2 x 4\n4 5 6 7\n", parsePcd, "non-number");
  expectIoError(kPcdHeader + "DATA lzma\n", parsePcd, "unknown DATA");
  expectIoError("FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n", parsePcd, "TYPE");
  expectIoError("FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n", parsePcd, "no 'z'");
  // A header that claims 2^40 points must fail before allocating anything.
  expectIoError("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1099511627776\nPOINTS 1099511627776\nDATA binary\n",
                parsePcd, "truncated");
  expectIoError("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1099511627776\nPOINTS 1099511627776\nDATA ascii\n1 2 3\n",
                parsePcd, "far fewer bytes");
}

TEST(Io, PlyAsciiAndBinaryWithOtherProperties) {
  const std::string ascii =
      "ply\nformat ascii 1.0\ncomment x\nelement vertex 2\nproperty double x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n1 2 3 255\n4 5 6 0\n";
  const PointCloud a = parsePly(ascii, "t");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.point(1), Eigen::Vector3f(4, 5, 6));

  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty uchar k\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  binary += char(7) + floats({-1, -2, -3});
  EXPECT_EQ(parsePly(binary, "t").point(0), Eigen::Vector3f(-1, -2, -3));
}

TEST(Io, MalformedPlyFilesGiveClearErrors) {
  expectIoError("solid cube\n", parsePly, "does not start with 'ply'");
  expectIoError("ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n", parsePly,
                "not supported");
  expectIoError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
                parsePly, "no 'z'");
  expectIoError("ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nend_header\n", parsePly,
                "list property");
  expectIoError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", parsePly,
                "unsupported property");
  expectIoError(
      "ply\nformat binary_little_endian 1.0\nelement vertex 1099511627776\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n",
      parsePly, "truncated");
  expectIoError("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n", parsePly, "no 'y'");
}

TEST(Io, PathsThatAreNotReadableFilesAreNamed) {
  EXPECT_THROW(readCloud(tempPath("missing.pcd")), IoError);
  try {
    readCloud(::testing::TempDir() + ".");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown point-cloud extension"), std::string::npos) << e.what();
  }
  const std::string dir = tempPath("dir.pcd");
  std::system(("mkdir -p " + dir).c_str());
  try {
    readCloud(dir);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST(Io, MatricesAre3x4Or4x4) {
  const Eigen::Matrix4f T = parseMatrix("1 0 0 0.5\n0 1 0 -1\n0 0 1 2\n", "m");
  EXPECT_FLOAT_EQ(T(0, 3), 0.5f);
  EXPECT_FLOAT_EQ(T(3, 3), 1.0f);
  EXPECT_EQ(parseMatrix("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", "m"), Eigen::Matrix4f::Identity());
  EXPECT_THROW(parseMatrix("1 2 3", "m"), IoError);
  EXPECT_THROW(parseMatrix("1 0 0 0 0 1 0 0 0 0 1 nan", "m"), IoError);
  const std::string path = tempPath("m.txt");
  writeFile(path, "1 0 0 1 0 1 0 2 0 0 1 3");
  EXPECT_FLOAT_EQ(readMatrix(path)(2, 3), 3.0f);
}

}  // namespace
}  // namespace fpps
