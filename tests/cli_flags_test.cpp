// Every command-line flag reaches what it names: each one, set, changes the
// description, the stop, the numbers or the files it promises to.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "cli_helpers.h"
#include "fpps/backend.h"
#include "fpps/io.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

using test::runCli;
using Json = nlohmann::json;

// A synthetic sequence of `frames` HDL-64E scans, written once per process.
std::string synthSequence() {
  static const std::string root = [] {
    const std::string dir = ::testing::TempDir() + "fpps_flags_" + std::to_string(::getpid());
    const auto r = runCli("synth --out " + dir + " --frames 6 --seed 4");
    EXPECT_EQ(r.status, 0) << r.err;
    return dir;
  }();
  return root + "/sequences/00";
}

Json alignJson(const std::string& flags) {
  const std::string v = synthSequence() + "/velodyne/";
  const auto r = runCli("align --source " + v + "000001.bin --target " + v + "000000.bin --sample 800 --json " + flags);
  EXPECT_EQ(r.status, 0) << flags << ": " << r.err;
  return r.status == 0 ? Json::parse(r.out) : Json::object({{"backend_description", ""}});
}

bool haveOpenCl() {
  const auto b = availableBackends();
  return std::find(b.begin(), b.end(), "opencl") != b.end();
}

TEST(CliFlags, BackendFlagsShowInTheDescription) {
  std::vector<std::pair<std::string, std::string>> cases = {{"--backend cpu --threads 1", "1 thread;"},
                                                            {"--backend cpu --threads 2", "2 threads"},
                                                            {"--backend flann --threads 2", "2 threads"}};
  if (haveOpenCl()) {
    cases.push_back({"--backend opencl --search brute", "brute search"});
    cases.push_back({"--backend opencl --search grid", "grid search"});
    cases.push_back({"--backend opencl --kernel-variant task", "task"});
    cases.push_back({"--backend opencl --work-group-size 8", "work-group 8"});
  }
  for (const auto& [flags, expected] : cases) {
    const std::string d = alignJson(flags)["backend_description"].get<std::string>();
    EXPECT_NE(d.find(expected), std::string::npos) << flags << " -> " << d;
  }
}

TEST(CliFlags, IterationAndEpsilonFlagsDecideTheStop) {
  const Json capped = alignJson("--max-iterations 2 --transformation-epsilon 0");
  EXPECT_EQ(capped["iterations"], 2);
  EXPECT_EQ(capped["stop_reason"], "maximum iterations reached");
  const Json loose = alignJson("--max-iterations 50 --transformation-epsilon 1e-2");
  const Json tight = alignJson("--max-iterations 50 --transformation-epsilon 1e-9");
  EXPECT_LT(loose["iterations"].get<int>(), tight["iterations"].get<int>());
  const Json near = alignJson("--max-correspondence-distance 0.05");
  EXPECT_NE(near["transformation"], tight["transformation"]) << "the distance changes the inliers";
}

TEST(CliFlags, PointToPlaneRadiusAndHuberChangeTheResult) {
  const Json plain = alignJson("--method point-to-plane");
  EXPECT_EQ(plain["stop_reason"].get<std::string>().find("degenerate"), std::string::npos);
  EXPECT_NE(alignJson("--method point-to-plane --huber 0.02")["transformation"], plain["transformation"]);
  EXPECT_NE(alignJson("--method point-to-plane --normal-radius 1.5")["transformation"], plain["transformation"]);
  EXPECT_NE(alignJson("")["transformation"], plain["transformation"]) << "point-to-point differs";
}

// The odometry summary: its settings line and the mean target size.
struct Summary {
  std::string settings;
  double target_points = 0;
  std::string poses;
};

Summary odometry(const std::string& flags) {
  const std::string poses = ::testing::TempDir() + "fpps_flags_poses_" + std::to_string(::getpid()) + ".txt";
  const auto r = runCli("odometry " + synthSequence() + " --poses " + poses + " " + flags);
  EXPECT_EQ(r.status, 0) << flags << ": " << r.err;
  Summary s;
  std::smatch m;
  if (std::regex_search(r.out, m, std::regex("odometry: ([^\\n]*)"))) s.settings = m[1];
  if (std::regex_search(r.out, m, std::regex("target points per frame: mean ([0-9.]+)")))
    s.target_points = std::stod(m[1]);
  s.poses = test::slurp(poses);
  return s;
}

TEST(CliFlags, OdometryFlagsReachTheEngine) {
  const Summary base = odometry("");
  EXPECT_EQ(base.settings, "point-to-plane, local map, constant-velocity prediction, deskew off, max distance 1 m");
  ASSERT_GT(base.target_points, 0);
  const Summary none = odometry("--init-model none");
  EXPECT_NE(none.settings.find("no prediction"), std::string::npos) << none.settings;
  EXPECT_NE(none.poses, base.poses);
  const Summary deskew = odometry("--deskew on");
  EXPECT_NE(deskew.settings.find("deskew on"), std::string::npos) << deskew.settings;
  EXPECT_NE(deskew.poses, base.poses);
  const Summary adaptive = odometry("--threshold adaptive");
  EXPECT_NE(adaptive.settings.find("adaptive max distance"), std::string::npos) << adaptive.settings;
  EXPECT_NE(adaptive.poses, base.poses);
  const Summary frame = odometry("--map frame");
  EXPECT_NE(frame.settings.find("frame to frame"), std::string::npos) << frame.settings;
  EXPECT_GT(frame.target_points, base.target_points) << "a whole scan against the thinned map";
  EXPECT_NE(odometry("--max-correspondence-distance 0.5").settings.find("max distance 0.5 m"), std::string::npos);
  // The map's own knobs: fewer points kept, or a smaller radius, mean a smaller target.
  EXPECT_LT(odometry("--points-per-voxel 1").target_points, odometry("--points-per-voxel 4").target_points);
  EXPECT_LT(odometry("--map-radius 20").target_points, base.target_points);
  EXPECT_GT(odometry("--map-voxel 0.3").target_points, base.target_points);
  const auto sparse = runCli("odometry " + synthSequence() + " --map-voxel 1.0");  // too sparse for 0.5 m normals
  EXPECT_EQ(sparse.status, 1);
  EXPECT_NE(sparse.err.find("lower the map voxel or raise the radius"), std::string::npos) << sparse.err;
  EXPECT_LT(odometry("--map-voxel 1.0 --normal-radius 1.5").target_points, base.target_points);
  EXPECT_GT(odometry("--with-last-scan").target_points, base.target_points);
  EXPECT_NE(odometry("--voxel-size 0.5").target_points, base.target_points);
  EXPECT_NE(odometry("--source-voxel 0").poses, base.poses);
  EXPECT_NE(odometry("--sample 300").poses, base.poses);
}

TEST(CliFlags, BenchFullCsvAndSweep) {
  const std::string base = ::testing::TempDir() + "fpps_flags_bench_" + std::to_string(::getpid());
  const auto full = runCli("bench " + synthSequence() + " --engines cpu --frames 0:1 --full --csv " + base + ".csv");
  ASSERT_EQ(full.status, 0) << full.err;
  EXPECT_NE(full.out.find("source = all points of frame i+1"), std::string::npos) << full.out;
  const std::string csv = test::slurp(base + ".csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 2) << csv;  // the header and one pair
  EXPECT_NE(csv.find("00,0,cpu,"), std::string::npos) << csv;
  const auto sampled = runCli("bench " + synthSequence() + " --engines cpu --frames 0:1 --sample 1000");
  EXPECT_NE(sampled.out.find("source = 1000 sampled points"), std::string::npos) << sampled.out;

  const auto sweep = runCli("bench --sweep --engines cpu --max-iterations 3 --sweep-out " + base + "_sweep");
  ASSERT_EQ(sweep.status, 0) << sweep.err;
  const std::string rows = test::slurp(base + "_sweep.csv");
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 9) << rows;  // header, 4 source sizes, 4 target sizes
  EXPECT_EQ(rows.find("flann"), std::string::npos) << "--engines chose cpu only";
  std::istringstream lines(rows);
  std::string line;
  std::getline(lines, line);
  EXPECT_NE(line.find(",candidates_per_search,answered_by_cache"), std::string::npos) << line;
  while (std::getline(lines, line)) {  // cpu counts: a number in both columns
    const std::size_t last = line.rfind(','), before = line.rfind(',', last - 1);
    EXPECT_GT(std::stod(line.substr(before + 1, last - before - 1)), 0.0) << line;
    EXPECT_GE(std::stod(line.substr(last + 1)), 0.0) << line;
  }
  EXPECT_NE(test::slurp(base + "_sweep.svg").find("<svg"), std::string::npos);
  EXPECT_EQ(runCli("bench --sweep --engines pcl").status, 1);
}

TEST(CliFlags, EvalReadsTumPosesAsKittiOnes) {
  const std::string base = ::testing::TempDir() + "fpps_flags_eval_" + std::to_string(::getpid());
  ASSERT_EQ(runCli("odometry " + synthSequence() + " --poses " + base + ".txt --tum " + base + ".tum").status, 0);
  const std::string gt = synthSequence() + "/../../poses/00.txt";
  const auto kitti = runCli("eval --poses " + base + ".txt --gt " + gt);
  const auto tum = runCli("eval --poses " + base + ".tum --gt " + gt);
  ASSERT_EQ(kitti.status, 0) << kitti.err;
  ASSERT_EQ(tum.status, 0) << tum.err;
  EXPECT_NE(kitti.out.find("absolute trajectory error"), std::string::npos) << kitti.out;
  auto number = [](const std::string& text, const std::string& after) {
    const std::size_t at = text.find(after);
    return at == std::string::npos ? -1.0 : std::stod(text.substr(at + after.size()));
  };
  const std::string ate = "absolute trajectory error (RMSE) ", rpe = "relative pose error per frame: mean ";
  EXPECT_GT(number(kitti.out, ate), 0.0);  // the same trajectory in either format (TUM's digits: 1e-6)
  EXPECT_NEAR(number(tum.out, ate), number(kitti.out, ate), 1e-6) << tum.out << kitti.out;
  EXPECT_NEAR(number(tum.out, rpe), number(kitti.out, rpe), 1e-6) << tum.out << kitti.out;
  const auto self = runCli("eval --poses " + base + ".tum --gt " + base + ".tum");
  EXPECT_NE(self.out.find("absolute trajectory error (RMSE) 0 m"), std::string::npos) << self.out;
}

}  // namespace
}  // namespace fpps

namespace fpps {
namespace {

TEST(CliFlags, FrameRangesOutsideTheSequenceAreNamed) {
  const std::string seq = synthSequence();
  const auto reversed = runCli("odometry " + seq + " --frames 3:1");
  EXPECT_EQ(reversed.status, 2);
  EXPECT_NE(reversed.err.find("A <= B"), std::string::npos) << reversed.err;
  for (const std::string verb : {"odometry", "bench --engines cpu"}) {
    const auto beyond = runCli(verb + " " + seq + " --frames 5:9");  // frames 0 to 5: no pair from 5
    EXPECT_EQ(beyond.status, 1) << verb;
    EXPECT_NE(beyond.err.find("frames 5 to 9 asked, sequence 00 has 6 (0 to 5)"), std::string::npos)
        << verb << ": " << beyond.err;
  }
  EXPECT_EQ(runCli("odometry " + seq + " --frames 4:9").status, 0) << "a range past the end ends at the last frame";
}

}  // namespace
}  // namespace fpps
