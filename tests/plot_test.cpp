// The SVGs fpps writes, read back as a reader's script would: axes, ticks
// and their labels, one polyline per trajectory, one labelled bar per engine.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "cli_helpers.h"
#include "evaluation/svg_plot.h"
#include "fpps/evaluation.h"

namespace fpps {
namespace {

std::vector<std::string> all(const std::string& svg, const std::string& pattern, int group = 1) {
  std::vector<std::string> out;
  const std::regex re(pattern);
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[group]);
  return out;
}

// A drive 60 m along x that bends 8 m in z, and an estimate that drifts from it.
Trajectory drive(double drift) {
  Trajectory t;
  for (int i = 0; i < 31; ++i) {
    Pose p = Pose::Identity();
    const double s = 2.0 * i;
    p(0, 3) = s;
    p(2, 3) = 8.0 * (s / 60) * (s / 60) + drift * s;
    t.push_back(p);
  }
  return t;
}

// (min, max) of the polyline's x and y page coordinates.
std::array<double, 4> bounds(const std::string& points) {
  std::array<double, 4> b{1e300, -1e300, 1e300, -1e300};
  std::stringstream in(points);
  for (std::string xy; in >> xy;) {
    const double x = std::stod(xy.substr(0, xy.find(','))), y = std::stod(xy.substr(xy.find(',') + 1));
    b[0] = std::min(b[0], x), b[1] = std::max(b[1], x), b[2] = std::min(b[2], y), b[3] = std::max(b[3], y);
  }
  return b;
}

TEST(Plot, NumbersHaveThreeSignificantDigits) {
  EXPECT_EQ(svg::number(63.9968), "64");
  EXPECT_EQ(svg::number(6.90644), "6.91");
  EXPECT_EQ(svg::number(0.0123456), "0.0123");
  EXPECT_EQ(svg::number(2.5), "2.5");
  EXPECT_EQ(svg::number(-40), "-40");
  EXPECT_EQ(svg::number(0), "0");
}

TEST(Plot, TicksAreRoundAndCoverTheRange) {
  const svg::Ticks t = svg::roundTicks(-3.2, 57.9);
  EXPECT_EQ(t.step, 10);
  EXPECT_EQ(t.values, (std::vector<double>{0, 10, 20, 30, 40, 50}));
  EXPECT_EQ(svg::roundTicks(0, 0.9, 5).step, 0.2);
  EXPECT_EQ(svg::decadeTicks(3, 2500).values, (std::vector<double>{10, 100, 1000}));
}

TEST(Plot, TrajectoryPlotHasAxesLegendAndOneLinePerTrajectory) {
  const Trajectory gt = drive(0), a = drive(0.01), b = drive(-0.02);
  const std::string svg = trajectoryPlotSvg({{"fpps", a}, {"KISS-ICP", b}}, gt, "raw drive");
  // Top view: ground truth and both estimates; error strip: both estimates.
  EXPECT_EQ(all(svg, "class='trajectory' data-name='([^']*)'"),
            (std::vector<std::string>{"ground truth", "fpps", "KISS-ICP", "fpps", "KISS-ICP"}));
  EXPECT_EQ(all(svg, "class='legend-entry'>([^<]*)<"), (std::vector<std::string>{"ground truth", "fpps", "KISS-ICP"}));
  EXPECT_EQ(all(svg, "class='axis-title [xy]'[^>]*>([^<]*)<"),
            (std::vector<std::string>{"x (m)", "z (m)", "frame", "error (cm)"}));
  const auto x_labels = all(svg, "class='tick-label x'[^>]*>([^<]*)<");
  const auto y_labels = all(svg, "class='tick-label y'[^>]*>([^<]*)<");
  EXPECT_GE(x_labels.size(), 6u);  // both panels
  EXPECT_GE(y_labels.size(), 4u);
  for (const auto& l : x_labels) EXPECT_LE(std::regex_replace(l, std::regex("[-.]"), "").size(), 3u) << l;
  EXPECT_EQ(all(svg, "<line class='tick x'").size(), x_labels.size());
  EXPECT_EQ(svg.find("raw drive") != std::string::npos, true);
  // Cropped to the path at one scale: the 60 m drive fills the panel's width,
  // and its 8 m bend is drawn at the same metres per pixel.
  const auto panel = all(svg, "class='axis' x='([^']*)' y='[^']*' width='([^']*)'", 2);
  const auto line = bounds(all(svg, "data-name='ground truth'[^>]*points='([^']*)'").at(0));
  const double width = std::stod(panel.at(0));
  EXPECT_GT(line[1] - line[0], 0.85 * width);
  EXPECT_NEAR((line[3] - line[2]) / (line[1] - line[0]), 8.0 / 60.0, 0.01);
}

TEST(Plot, TopViewIsTheGroundPlaneOfAVelodyneFrameToo) {
  Trajectory gt = drive(0);  // x, z: KITTI's camera frame; turned into a Velodyne frame's x, y
  for (Pose& p : gt) std::swap(p(1, 3), p(2, 3));
  const std::string svg = trajectoryPlotSvg({{"fpps", gt}}, gt, "velodyne");
  EXPECT_EQ(all(svg, "class='axis-title [xy]'[^>]*>([^<]*)<").at(1), "y (m)");
}

TEST(Plot, TrajectoryPlotRefusesMismatchedTrajectories) {
  const Trajectory full = drive(0), part(full.begin(), full.begin() + 5);
  EXPECT_THROW(trajectoryPlotSvg({{"longer than the ground truth", full}}, part, "x"), std::invalid_argument);
  EXPECT_THROW(trajectoryPlotSvg(std::vector<NamedTrajectory>{}, drive(0), "x"), std::invalid_argument);
}

TEST(Plot, EvalComparesSeveralTrajectoriesInOnePlot) {
  const std::string dir = ::testing::TempDir() + "fpps_plot_eval_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const Trajectory& t) {
    std::ofstream out(dir + "/" + name);
    for (const Pose& p : t) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) out << p(r, c) << (r == 2 && c == 3 ? "\n" : " ");
    }
  };
  write("gt.txt", drive(0)), write("a.txt", drive(0.01)), write("b.txt", drive(-0.02));
  const auto r = test::runCli("eval --gt " + dir + "/gt.txt --poses " + dir + "/a.txt --poses " + dir +
                              "/b.txt --name fpps --name other --plot " + dir + "/p.svg");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("== other"), std::string::npos) << r.out;
  const std::string svg = test::slurp(dir + "/p.svg");
  EXPECT_EQ(all(svg, "class='legend-entry'>([^<]*)<"), (std::vector<std::string>{"ground truth", "fpps", "other"}));
  EXPECT_EQ(test::runCli("eval --gt " + dir + "/gt.txt --poses " + dir + "/a.txt --name x --name y").status, 1);
}

TEST(Plot, BenchDrawsOneLabelledBarPerEngineAndAddsPeersRecords) {
  const std::string dir = ::testing::TempDir() + "fpps_plot_bench_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const auto r =
      test::runCli("bench --synthetic-frames 3 --engines flann,cpu --json " + dir + "/b.json --plot " + dir + "/b.svg");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json records = nlohmann::json::parse(test::slurp(dir + "/b.json"));
  const std::string svg = test::slurp(dir + "/b.svg");
  const auto names = all(svg, "class='bar' data-name='([^']*)'");
  const auto values = all(svg, "class='bar' data-name='[^']*' data-value='([^']*)'");
  ASSERT_EQ(names, (std::vector<std::string>{"fpps flann", "fpps cpu"}));
  for (std::size_t k = 0; k < names.size(); ++k)
    EXPECT_NEAR(std::stod(values[k]), records[k]["median_ms"].get<double>(), 1e-3 * std::stod(values[k]));
  EXPECT_EQ(all(svg, "class='bar-label'[^>]*>([^<]*)<"), names);
  EXPECT_EQ(all(svg, "class='tick-label x'[^>]*>([^<]*)<").empty(), false);
  // A peer's records in the same form stand beside fpps's.
  std::ofstream(dir + "/peer.json")
      << R"json([{"engine": "small_gicp (2 threads)", "sequence": "00", "median_ms": 40.5}])json";
  const auto p = test::runCli("bench --from " + dir + "/b.json," + dir + "/peer.json --plot " + dir + "/c.svg");
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_EQ(all(test::slurp(dir + "/c.svg"), "class='bar' data-name='([^']*)'"),
            (std::vector<std::string>{"fpps flann", "fpps cpu", "small_gicp (2 threads)"}));
  EXPECT_EQ(test::runCli("bench --from " + dir + "/b.svg --plot " + dir + "/d.svg").status, 1);
  EXPECT_EQ(test::runCli("bench --from " + dir + "/b.json").status, 1);
}

}  // namespace
}  // namespace fpps
