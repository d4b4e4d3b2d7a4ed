#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_helpers.h"
#include "fpps/backend.h"
#include "fpps/evaluation.h"
#include "fpps/io.h"
#include "fpps/normals.h"
#include "fpps/synthetic.h"
#include "fpps/version.h"
#include "test_data.h"

namespace fpps {
namespace {

using test::runCli;

TEST(Cli, DemoRecoversTheSyntheticMotion) {
  const auto r = runCli("align --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_LT(j["translation_error_m"].get<double>(), 0.05);
  EXPECT_TRUE(j["converged"].get<bool>());
  const auto plain = runCli("align");
  EXPECT_EQ(plain.status, 0) << plain.err;
  EXPECT_NE(plain.out.find("recovered motion"), std::string::npos);
}

TEST(Cli, VersionIsTheProjects) {
  const auto r = runCli("--version");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, std::string("fpps ") + version() + "\n");
  EXPECT_EQ(std::string(version()), FPPS_PROJECT_VERSION);
}

TEST(Cli, AlignReportsTheEstimatesCovariance) {
  const auto j = nlohmann::json::parse(runCli("align --json").out);
  const auto c = j["covariance"].get<std::vector<double>>();  // 6x6, row-major: rotation, translation
  ASSERT_EQ(c.size(), 36u);
  for (int r = 0; r < 6; ++r) {
    EXPECT_GT(c[7 * r], 0.0) << "variance " << r;
    for (int k = 0; k < 6; ++k) EXPECT_EQ(c[6 * r + k], c[6 * k + r]);
  }
  EXPECT_LT(std::sqrt(std::max({c[21], c[28], c[35]})), 0.01);  // a converged synthetic scene: below 1 cm
  const auto w = j["weakest_translation"].get<std::vector<double>>();
  ASSERT_EQ(w.size(), 3u);
  EXPECT_NEAR(std::hypot(w[0], w[1], w[2]), 1.0, 1e-9);
  // The largest eigenvalue of the translation block bounds its diagonal.
  EXPECT_GE(j["weakest_translation_std"].get<double>(), std::sqrt(std::max({c[21], c[28], c[35]})) * (1 - 1e-12));
  EXPECT_NE(runCli("align").out.find("uncertainty  1 sigma: translation "), std::string::npos);
}

TEST(Cli, AlignRunsGicp) {
  const auto r = runCli("align --json --method gicp");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_LT(j["translation_error_m"].get<double>(), 0.05);
  EXPECT_EQ(j["covariance"].get<std::vector<double>>().size(), 36u);
  const auto bad = runCli("align --method gicp --gicp-neighbors 2");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("gicp-neighbors"), std::string::npos) << bad.err;
}

TEST(Cli, MainJobIsOdometryOnASyntheticSequence) {
  const auto r = runCli("");  // the README's main job
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("99 frames registered"), std::string::npos) << r.out;
  // The measured-best odometry, said in the summary, well under 1 % drift (measured 0.08 %).
  EXPECT_NE(r.out.find("odometry: point-to-plane, local map, constant-velocity prediction"), std::string::npos)
      << r.out;
  const auto at = r.out.find("m: translation ");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_LT(std::stod(r.out.substr(at + 15)), 0.3) << r.out;
}

// Range errors say the rule in words, not CLI11's range down to DBL_MAX's 309 digits.
TEST(Cli, NumericFlagErrorsAreReadable) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"align --max-correspondence-distance -1", "must be > 0 (got -1)"},
      {"align --max-iterations 0", "must be > 0 (got 0)"},
      {"align --transformation-epsilon -1e-5", "must be >= 0 (got -1e-5)"},
      {"align --huber -0.1", "must be >= 0"},
      {"align --normal-radius abc", "'abc' is not a number"},
      {"odometry --voxel-size 0", "must be > 0"},
      {"odometry --source-voxel -1", "must be >= 0"},
      {"bench --repeats 0", "must be > 0"},
      {"fpga-model --source -5", "must be > 0"}};
  for (const auto& [args, message] : cases) {
    const auto r = runCli(args);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(r.err.find("179769"), std::string::npos) << args << ": " << r.err;
  }
}

TEST(Cli, AlignJsonHasTheDocumentedFields) {
  const std::string a = test::dataDir() + "/pcl/bun0.pcd", b = test::dataDir() + "/pcl/bun4.pcd";
  FPPS_REQUIRE_FILE(a);
  for (const auto& backend : test::runnableBackends()) {
    const auto r = runCli("align --source " + b + " --target " + a + " --backend " + backend + " --json --repeat 3");
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);  // exactly one JSON object
    for (const char* key : {"backend", "source_points", "target_points", "converged", "iterations", "fitness",
                            "time_ms", "init_ms", "transformation"})
      EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j["backend"], backend);
    EXPECT_EQ(j["source_points"], 361);
    EXPECT_EQ(j["target_points"], 397);
    EXPECT_EQ(j["transformation"].size(), 16u);
  }
}

TEST(Cli, SamplingInitAndOutputFiles) {
  // A source 3 m and 0.3 rad away: beyond ICP's 1 m reach from the identity,
  // within it from the --init guess (the truth, 10 cm and 0.01 rad off).
  const std::string base = ::testing::TempDir() + "fpps_init_" + std::to_string(::getpid());
  const PointCloud target = sampleStreetScene(20000, 6, 1);
  const Eigen::Matrix4f motion = rigidMotion(0.3, 0, 0, {3, 1, 0});
  writeCloud(base + "_target.pcd", target);
  writeCloud(base + "_source.pcd", transformed(sampleStreetScene(5000, 6, 2), motion));
  const Eigen::Matrix4f truth = motion.inverse(), guess = rigidMotion(0.01, 0, 0, {0.1, -0.05, 0}) * truth;
  std::ofstream(base + "_init.txt") << guess.topRows<3>() << "\n";
  const std::string align = "align --source " + base + "_source.pcd --target " + base + "_target.pcd --sample 400 " +
                            "--seed 3 --max-iterations 50 --json";
  const auto r = runCli(align + " --init " + base + "_init.txt --output " + base + "_out.ply");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["source_points"], 400);
  const std::vector<double> m = j["transformation"].get<std::vector<double>>();
  for (int row = 0; row < 3; ++row) EXPECT_NEAR(m[std::size_t(4 * row + 3)], truth(row, 3), 0.1) << "row " << row;
  const auto plain = nlohmann::json::parse(runCli(align).out);  // no guess: stuck far from the truth
  EXPECT_GT(std::fabs(plain["transformation"][3].get<double>() - truth(0, 3)), 0.5) << plain.dump();
  // The output is the 400 sampled points, aligned: among the target's points
  // (~0.2 m apart; unaligned, they lie metres away).
  const PointCloud out = readCloud(base + "_out.ply");
  ASSERT_EQ(out.size(), 400u);
  auto flann = makeBackend("flann");
  flann->setTarget(target);
  flann->setSource(out);
  EXPECT_GT(flann->correspondences(Eigen::Matrix4f::Identity(), 0.3 * 0.3).size(), 360u);
  EXPECT_EQ(nlohmann::json::parse(runCli(align).out)["transformation"], plain["transformation"])
      << "the same seed, the same sample";
}

TEST(Cli, PointToPlaneWithNormalsFromAPcd) {
  // A scene of planes with exact normals, written as PCL writes PointNormal clouds.
  const PointCloud target = sampleStreetScene(20000, 5, 1);
  const Normals n = estimateNormals(target, NormalOptions{});
  const std::string base = ::testing::TempDir() + "fpps_normals_" + std::to_string(::getpid());
  std::ofstream t(base + "_target.pcd");
  t << "FIELDS x y z normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\n"
    << "WIDTH " << target.size() << "\nHEIGHT 1\nPOINTS " << target.size() << "\nDATA ascii\n";
  for (std::size_t i = 0; i < target.size(); ++i) {
    const Eigen::Vector3f p = target.point(i);
    t << p.x() << " " << p.y() << " " << p.z();
    for (int a = 0; a < 3; ++a)
      if (n.nxyz[4 * i + 3] > 0)
        t << " " << n.nxyz[4 * i + std::size_t(a)];
      else
        t << " nan";
    t << "\n";
  }
  t.close();
  const Eigen::Matrix4f motion = rigidMotion(0.01, 0, 0, {0.3, 0, 0});
  writeCloud(base + "_source.pcd", transformed(sampleStreetScene(3000, 5, 2), motion));
  const auto r = runCli("align --source " + base + "_source.pcd --target " + base + "_target.pcd --target-normals " +
                        base + "_target.pcd --method point-to-plane --max-iterations 50 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["converged"].get<bool>());
  const std::vector<double> m = j["transformation"].get<std::vector<double>>();
  const Eigen::Matrix4f expected = motion.inverse();
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(m[std::size_t(4 * r + 3)], expected(r, 3), 0.02) << "translation " << r;
  const auto wrong = runCli("align --source " + base + "_source.pcd --target " + base +
                            "_target.pcd --target-normals " + base + "_source.pcd --method point-to-plane");
  EXPECT_NE(wrong.status, 0);
  EXPECT_NE(wrong.err.find("normal_x"), std::string::npos) << wrong.err;
}

TEST(Cli, ErrorsAreOneClearLineAndNonZero) {
  const auto missing = runCli("align --source /nonexistent.bin --target /nonexistent.bin");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("/nonexistent.bin"), std::string::npos) << missing.err;

  const std::string bad = ::testing::TempDir() + "fpps_bad.bin";
  std::ofstream(bad) << "12345";
  const auto malformed = runCli("align --source " + bad + " --target " + bad);
  EXPECT_EQ(malformed.status, 1);
  EXPECT_NE(malformed.err.find("not a multiple of 16"), std::string::npos) << malformed.err;

  EXPECT_EQ(runCli("align --max-iterations -3").status, 2);
  EXPECT_EQ(runCli("align --no-such-flag").status, 2);
  EXPECT_EQ(runCli("align --source " + bad).status, 2);
  const auto backend = runCli("align --backend nosuch");
  EXPECT_EQ(backend.status, 1);
  EXPECT_NE(backend.err.find("available"), std::string::npos) << backend.err;
}

TEST(Cli, OdometryReadsAFrameStreamAndSendsRecordingsToThePythonCommand) {
  const std::string bag = ::testing::TempDir() + "fpps_drive.bag";
  std::ofstream(bag) << "#ROSBAG V2.0\n";
  const auto recording = runCli("odometry " + bag);
  EXPECT_EQ(recording.status, 1);
  EXPECT_NE(recording.err.find("pip install"), std::string::npos) << recording.err;
  const auto topic = runCli("odometry " + ::testing::TempDir() + " --topic /points");
  EXPECT_EQ(topic.status, 2);
  EXPECT_NE(topic.err.find("is not a recording"), std::string::npos) << topic.err;
  // A stream of one frame: a clear error from the stream's odometry, which needs two.
  const std::string one = ::testing::TempDir() + "fpps_one.fpps";
  std::ofstream(one, std::ios::binary) << std::string("FPPSFS01\1\0\0\0\0\0\0\0\0\0\0\0", 20) << std::string(24, '\0');
  const auto stream = runCli("odometry - < " + one);
  EXPECT_EQ(stream.status, 1);
  EXPECT_NE(stream.err.find("needs at least two frames"), std::string::npos) << stream.err;
  const auto garbage = runCli("odometry - < " + bag);
  EXPECT_EQ(garbage.status, 1);
  EXPECT_NE(garbage.err.find("standard input: not an fpps frame stream"), std::string::npos) << garbage.err;
}

// A scan that cannot be registered (its points a kilometre away) does not
// end the run: it is posed by the prediction, named on stderr, counted in
// the summary and flagged in --csv; every frame has a pose.
TEST(Cli, OdometryGoesOnPastAFrameThatCannotBeRegistered) {
  const std::string root = ::testing::TempDir() + "fpps_unregistered";
  std::system(("rm -rf " + root).c_str());
  ASSERT_EQ(runCli("synth --out " + root + " --frames 8 --seed 3").status, 0);
  PointCloud away;
  for (int i = 0; i < 50; ++i) away.push_back(1000.0f + float(i), 1000.0f, 0.0f);
  writeCloud(root + "/sequences/00/velodyne/000004.bin", away);
  const auto r = runCli("odometry " + root + "/sequences/00 --csv " + root + "/frames.csv --poses " + root + "/p.txt");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("frame 4 not registered (fewer than 3 correspondences"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("6 frames registered, 1 not (posed by the prediction)"), std::string::npos) << r.out;
  const auto registered = test::csvColumn(root + "/frames.csv", "registered");
  ASSERT_EQ(registered.size(), 7u);
  for (std::size_t i = 0; i < registered.size(); ++i) EXPECT_EQ(registered[i], i == 3 ? "0" : "1") << "frame " << i + 1;
  EXPECT_EQ(readKittiPoses(root + "/p.txt").size(), 8u);
}

TEST(Cli, OdometryWithAMotionPriorFollowsASwungSensor) {
  const std::string root = ::testing::TempDir() + "fpps_swung";
  ASSERT_EQ(runCli("synth --out " + root + " --frames 10 --seed 4 --heading-swing 10").status, 0);
  const std::string seq = root + "/sequences/00", ate = "absolute trajectory error (RMSE) ";
  // Constant velocity alone mispredicts each +-20 degree step; the coarse
  // first alignment (on by default) recovers it, as the prior does.
  const auto constant_velocity = runCli("odometry " + seq + " --coarse-to-fine off");
  const auto coarse_to_fine = runCli("odometry " + seq);
  ASSERT_EQ(coarse_to_fine.status, 0) << coarse_to_fine.err;
  EXPECT_LT(test::numberAfter(coarse_to_fine.out, ate), 0.03) << coarse_to_fine.out;
  EXPECT_GE(test::numberAfter(coarse_to_fine.out, ate), 0.0) << coarse_to_fine.out;
  const auto by_frame = runCli("odometry " + seq + " --prior " + root + "/poses/00.txt --tum " + root + "/out.tum");
  ASSERT_EQ(by_frame.status, 0) << by_frame.err;
  EXPECT_NE(by_frame.out.find("motion prior prediction"), std::string::npos) << by_frame.out;
  const auto by_time = runCli("odometry " + seq + " --prior " + root + "/out.tum");
  ASSERT_EQ(by_time.status, 0) << by_time.err;
  EXPECT_TRUE(constant_velocity.status != 0 || test::numberAfter(constant_velocity.out, ate) > 1.0)
      << constant_velocity.out;
  EXPECT_LT(test::numberAfter(by_frame.out, ate), 0.03) << by_frame.out;
  EXPECT_GE(test::numberAfter(by_frame.out, ate), 0.0) << by_frame.out;
  EXPECT_LT(test::numberAfter(by_time.out, ate), 0.05) << by_time.out;
  EXPECT_GE(test::numberAfter(by_time.out, ate), 0.0) << by_time.out;
  std::system(("head -n 3 " + root + "/poses/00.txt > " + root + "/short.txt").c_str());
  const auto short_prior = runCli("odometry " + seq + " --prior " + root + "/short.txt");
  EXPECT_EQ(short_prior.status, 1);
  EXPECT_NE(short_prior.err.find("3 poses, no prior for frame 3"), std::string::npos) << short_prior.err;
  const auto missing = runCli("odometry " + seq + " --prior " + root + "/none.txt");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("none.txt"), std::string::npos) << missing.err;
}

TEST(Cli, FpgaModelSizesABuild) {
  const auto r =
      runCli("fpga-model --variant opencl --pe 128 --cu 1 --clock 300 --source 4096 --target 122000 --iterations 10");
  ASSERT_EQ(r.status, 0) << r.err;
  // 32 tiles x ~122k cycles at 300 MHz: ~13 ms per iteration.
  EXPECT_NE(r.out.find("time per iteration    13."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("target                in HBM"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("on chip"), std::string::npos) << "the OpenCL C task keeps no target on chip";
  EXPECT_NE(r.out.find("assumes               II = 1"), std::string::npos) << r.out;
  // Every fp32 operator: 128 PEs x (3 x 3 + 5 x 2) + the transform's 9 x 3 + 9 x 2 + the
  // accumulator's 25 x 3 + 6 x 2 (the OpenCL C kernel rounds with rint, in fabric).
  EXPECT_NE(r.out.find("per unit 2564 = 128 PEs x 19 + transform 45 + accumulate 87"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SLR0 ~2564 (96 %), SLR1 ~0 (0 %) of ~2678 each"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("WARNING"), std::string::npos) << "2564 DSPs fit SLR0's 2976 less 10 %";
  EXPECT_NE(r.out.find("NOTE: over 80 % of an SLR's DSPs"), std::string::npos) << r.out;
  EXPECT_NE(runCli("fpga-model --pe 160").out.find("WARNING: more DSPs than an SLR offers"), std::string::npos)
      << "160 x 19 + 196 DSPs do not";
  // Two units of 128 PEs: one in each SLR, each fits; three put two in SLR0.
  EXPECT_NE(runCli("fpga-model --pe 128 --cu 2").out.find("SLR0 ~2628 (98 %), SLR1 ~2628"), std::string::npos);
  EXPECT_NE(runCli("fpga-model --pe 128 --cu 3").out.find("SLR0 ~5256 (196 %), SLR1 ~2628"), std::string::npos);
  // No flags: the default build (kernels/hls/fpps_build_defaults.h, which CMake reads too): the HLS
  // kernel (Vitis 2023.2+), whose rounding adds 32 fadd to the accumulator, and it fits with room.
  const auto d = runCli("fpga-model");
  EXPECT_NE(d.out.find("hls kernel, 2 compute units of 64 PEs at 300 MHz"), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("per unit 1412 = 64 PEs x 19 + transform 45 + accumulate 151"), std::string::npos) << d.out;
  EXPECT_EQ(d.out.find("WARNING"), std::string::npos) << d.out;
  EXPECT_EQ(d.out.find("NOTE"), std::string::npos) << d.out;
  // The HLS wrapper: three arrays of FPPS_MAX_TARGET floats as declared, 96 URAMs a unit, the
  // device's total for all units.
  const auto hls = runCli("fpga-model --variant hls --target 200000 --cu 2");
  ASSERT_EQ(hls.status, 0) << hls.err;
  EXPECT_NE(hls.out.find("3 arrays of 131072 floats (FPPS_MAX_TARGET), 1.57 MB a unit: 96 URAM288 (or 384 BRAM36) "
                         "a unit, 192 of the device's 640 URAM288"),
            std::string::npos)
      << hls.out;
  EXPECT_NE(hls.out.find("exceeds the on-chip capacity"), std::string::npos) << hls.out;
  // Two units halve the tiles each one streams.
  const auto one = runCli("fpga-model --source 4096 --pe 16 --cu 1"),
             two = runCli("fpga-model --source 4096 --pe 16 --cu 2");
  EXPECT_NE(one.out.find("256 tiles"), std::string::npos) << one.out;
  EXPECT_NE(two.out.find("128 tiles"), std::string::npos) << two.out;
  EXPECT_EQ(runCli("fpga-model --pe 0").status, 2);
}

TEST(Cli, DevicesListsEveryBackend) {
  const auto r = runCli("devices");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const auto& b : availableBackends()) EXPECT_NE(r.out.find(b), std::string::npos) << b;
}

}  // namespace
}  // namespace fpps
