// Every command-line flag reaches what it names: each one, set, changes the
// description, the stop, the numbers or the files it promises to.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "cli_helpers.h"
#include "fpps/backend.h"
#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/sequence.h"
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

// The library's own answer on alignJson's pair: the paper's settings (the
// CLI's defaults), then what `configure` sets through the setters.
Json libraryAlign(const std::string& backend, BackendOptions options,
                  const std::function<void(IterativeClosestPoint&)>& configure) {
  const std::string v = synthSequence() + "/velodyne/";
  IterativeClosestPoint icp(backend, options);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  configure(icp);
  icp.setInputSource(randomSample(finitePoints(readCloud(v + "000001.bin")), 800, 1));
  icp.setInputTarget(readCloud(v + "000000.bin"));
  const Eigen::Matrix4f T = icp.align();
  std::vector<double> m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(T(r, c));
  return {{"transformation", m}, {"iterations", icp.getIterations()}};
}

struct FlagCase {
  std::string flags, backend = "cpu";
  std::function<void(IterativeClosestPoint&)> configure = [](IterativeClosestPoint&) {};
  std::function<void(BackendOptions&)> options = [](BackendOptions&) {};
  bool changes_the_answer = true;  // against the defaults'
};

// Point-to-plane with the normal options `set` changes.
std::function<void(IterativeClosestPoint&)> planeWith(const std::function<void(NormalOptions&)>& set) {
  return [set](IterativeClosestPoint& icp) {
    icp.setMethod(Method::PointToPlane);
    NormalOptions n;
    set(n);
    icp.setNormalOptions(n);
  };
}

TEST(CliFlags, EachIcpFlagGivesWhatItsSetterGives) {
  std::vector<FlagCase> cases = {
      {"--max-iterations 3", "cpu", [](auto& icp) { icp.setMaximumIterations(3); }},
      {"--max-correspondence-distance 0.3", "cpu", [](auto& icp) { icp.setMaxCorrespondenceDistance(0.3); }},
      {"--transformation-epsilon 1e-3", "cpu", [](auto& icp) { icp.setTransformationEpsilon(1e-3); }},
      {"--method point-to-plane", "cpu", [](auto& icp) { icp.setMethod(Method::PointToPlane); }},
      {"--method point-to-plane --normal-radius 1.5", "cpu", planeWith([](NormalOptions& n) { n.radius = 1.5; })},
      {"--method point-to-plane --normal-neighbors 20", "cpu", planeWith([](NormalOptions& n) { n.neighbors = 20; })},
      {"--method point-to-plane --huber 0.02", "cpu",
       [](auto& icp) {
         icp.setMethod(Method::PointToPlane);
         icp.setHuberThreshold(0.02);
       }},
      {"--anderson 4", "cpu", [](auto& icp) { icp.setAndersonAcceleration(4); }},
      {"--method gicp", "cpu", [](auto& icp) { icp.setMethod(Method::Gicp); }},
      {"--method gicp --gicp-neighbors 10", "cpu",
       [](auto& icp) {
         icp.setMethod(Method::Gicp);
         GicpOptions o;
         o.neighbors = 10;
         icp.setGicpOptions(o);
       }},
      {"--backend flann --threads 2", "flann", {}, [](auto& o) { o.threads = 2; }, false},
      {"--backend cpu --threads 1", "cpu", {}, [](auto& o) { o.threads = 1; }, false}};
  if (haveOpenCl()) {
    cases.push_back({"--backend opencl --search brute", "opencl", {}, [](auto& o) { o.search = "brute"; }, false});
    cases.push_back({"--backend opencl --kernel-variant task --work-group-size 8",
                     "opencl",
                     {},
                     [](auto& o) {
                       o.variant = "task";
                       o.work_group_size = 8;
                     },
                     false});
    cases.push_back({"--backend opencl --device cpu", "opencl", {}, [](auto& o) { o.device = "cpu"; }, false});
    cases.push_back({std::string("--backend opencl --kernel-dir ") + FPPS_KERNEL_DIR,
                     "opencl",
                     {},
                     [](auto& o) { o.kernel_dir = FPPS_KERNEL_DIR; },
                     false});
  }
  const Json defaults = alignJson("");
  ASSERT_EQ(defaults["transformation"], libraryAlign("cpu", {}, [](auto&) {})["transformation"]);
  for (auto& c : cases) {
    BackendOptions o;
    c.options(o);
    const auto configure = c.configure ? c.configure : [](IterativeClosestPoint&) {};
    const Json cli = alignJson(c.flags), lib = libraryAlign(c.backend, o, configure);
    EXPECT_EQ(cli["transformation"], lib["transformation"]) << c.flags;
    EXPECT_EQ(cli["iterations"], lib["iterations"]) << c.flags;
    if (c.changes_the_answer) {
      EXPECT_NE(cli["transformation"], defaults["transformation"]) << c.flags;
    }
  }
}

// Flags that name a device, a folder or a file: a wrong one is named in the error.
TEST(CliFlags, DeviceKernelDirAndXclbinReachTheBackend) {
  const std::string v = synthSequence() + "/velodyne/";
  auto align = [&](const std::string& flags) {
    return runCli("align --source " + v + "000001.bin --target " + v + "000000.bin --sample 800 " + flags);
  };
  const auto xclbin = align("--backend xrt --xclbin /nonexistent/fpps_test.xclbin");
  EXPECT_EQ(xclbin.status, 1);
  EXPECT_NE(xclbin.err.find("/nonexistent/fpps_test.xclbin"), std::string::npos) << xclbin.err;
  if (!haveOpenCl()) return;
  const auto device = align("--backend opencl --device no-such-device-xyz");
  EXPECT_EQ(device.status, 1);
  EXPECT_NE(device.err.find("no OpenCL device matches 'no-such-device-xyz'"), std::string::npos) << device.err;
  const std::string broken = ::testing::TempDir() + "fpps_flags_kernels_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p " + broken).c_str()), 0);
  std::ofstream(broken + "/nn_accumulate.cl")
      << "__kernel void nn_accumulate(__global float* x) { x[0] = nope_xyz; }\n";
  const auto dir = align("--backend opencl --search brute --kernel-dir " + broken);
  EXPECT_EQ(dir.status, 1);
  EXPECT_NE(dir.err.find("nope_xyz"), std::string::npos) << dir.err;
}

// bench --constant-velocity: each pair starts from the engine's previous
// motion, so on a steady synthetic drive the pairs after the first need fewer iterations.
TEST(CliFlags, BenchConstantVelocityStartsFromThePreviousMotion) {
  const std::string base = ::testing::TempDir() + "fpps_flags_cv_" + std::to_string(::getpid());
  auto iterations = [&](const std::string& flags, const std::string& csv) {
    const auto r = runCli("bench " + synthSequence() + " --engines cpu --frames 0:5 --csv " + csv + " " + flags);
    EXPECT_EQ(r.status, 0) << r.err;
    std::istringstream lines(test::slurp(csv));
    std::string line, header;
    std::getline(lines, header);
    std::size_t column = 0;
    for (std::size_t at = 0; at < header.find("iterations"); ++at) column += header[at] == ',';
    int total = 0;
    for (int pair = 0; std::getline(lines, line); ++pair) {
      std::istringstream cells(line);
      std::string cell;
      for (std::size_t c = 0; c <= column; ++c) std::getline(cells, cell, ',');
      if (pair) total += std::stoi(cell);  // the first pair has no previous motion
    }
    return std::pair{total, r.out};
  };
  const auto [identity, identity_out] = iterations("", base + "_id.csv");
  const auto [velocity, velocity_out] = iterations("--constant-velocity", base + "_cv.csv");
  EXPECT_NE(identity_out.find("identity initial guess"), std::string::npos) << identity_out;
  EXPECT_NE(velocity_out.find("constant-velocity initial guess"), std::string::npos) << velocity_out;
  EXPECT_LT(velocity, identity);
}

TEST(CliFlags, SynthSequenceNamesTheFolder) {
  const std::string dir = ::testing::TempDir() + "fpps_flags_synth_" + std::to_string(::getpid());
  ASSERT_EQ(runCli("synth --out " + dir + " --frames 2 --sequence 05").status, 0);
  EXPECT_EQ(readSequence(dir + "/sequences/05").scans.size(), 2u);
  EXPECT_FALSE(test::slurp(dir + "/poses/05.txt").empty());
}

// fpga-model's sizing knobs, against the model's arithmetic written out here.
TEST(CliFlags, FpgaModelKnobsEnterItsArithmetic) {
  auto number = [](const std::string& out, const std::string& after) {
    const std::size_t at = out.find(after);
    return at == std::string::npos ? -1.0 : std::stod(out.substr(at + after.size()));
  };
  // 64 PEs, 1 unit, 4096 x 122000, the OpenCL C kernel: 64 tiles of (64 + 122000 + 63 (the register
  // chain's drain) + 120 + record x 64) cycles; the HLS kernel copies the target on chip first.
  for (int record : {1, 8, 40}) {
    const auto r = runCli("fpga-model --variant opencl --pe 64 --cu 1 --record-cycles " + std::to_string(record));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NEAR(number(r.out, "cycles per iteration  "), 64.0 * (64 + 122000 + 63 + 120 + record * 64), 0.001 * 7.8e6)
        << r.out;
    const auto hls = runCli("fpga-model --pe 64 --cu 1 --record-cycles " + std::to_string(record));
    EXPECT_NEAR(number(hls.out, "cycles per iteration  "), 64.0 * (64 + 122000 + 63 + 120 + record * 64) + 122000,
                0.001 * 7.8e6)
        << hls.out;
  }
  // --dsp-per-pe replaces the PE's 19 (adders in fabric: 9); the transform's 45 and the
  // accumulator's 87 (OpenCL C) stay.
  const auto lut = runCli("fpga-model --variant opencl --pe 64 --cu 1 --dsp-per-pe 9");
  EXPECT_NE(lut.out.find("per unit 708 = 64 PEs x 9 + transform 45 + accumulate 87"), std::string::npos) << lut.out;
  EXPECT_NE(lut.out.find("SLR0 ~708 (26 %), SLR1 ~0"), std::string::npos) << lut.out;
  const auto small = runCli("fpga-model --variant hls --cu 1 --max-target 8192 --target 9000");
  EXPECT_NE(small.out.find("3 arrays of 8192 floats (FPPS_MAX_TARGET), 0.10 MB a unit: 6 URAM288"), std::string::npos)
      << small.out;
  EXPECT_NE(small.out.find("exceeds the on-chip capacity"), std::string::npos) << small.out;
  EXPECT_EQ(runCli("fpga-model --variant hls --cu 1 --max-target 9000 --target 9000").out.find("exceeds"),
            std::string::npos);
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
  // Too sparse for 0.5 m normals: the frames that find none are posed by the prediction, each named with the
  // cause, and the run goes on to its end.
  const auto sparse = runCli("odometry " + synthSequence() + " --map-voxel 1.0");
  EXPECT_EQ(sparse.status, 0) << sparse.err;
  EXPECT_NE(sparse.err.find("not registered"), std::string::npos) << sparse.err;
  EXPECT_NE(sparse.err.find("lower the map voxel or raise the radius"), std::string::npos) << sparse.err;
  EXPECT_NE(sparse.out.find("not (posed by the prediction)"), std::string::npos) << sparse.out;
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
