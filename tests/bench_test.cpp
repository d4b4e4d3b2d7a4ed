// fpps bench: its statistics and a smoke run with every engine.
#include <gtest/gtest.h>
#include <unistd.h>

#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/bench_stats.h"
#include "cli_helpers.h"
#include "fpps/backend.h"
#include "fpps/io.h"
#include "test_data.h"

namespace fpps {
namespace {

using cli::mean;
using cli::quantile;
using cli::speedup;

TEST(BenchStats, MedianP99AndSpeedup) {
  EXPECT_EQ(quantile({3, 1, 2}, 0.5), 2);
  EXPECT_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(quantile(hundred, 0.99), 99);  // nearest rank: ceil(0.99 * 100) = 99th value
  EXPECT_EQ(quantile({5}, 0.99), 5);
  EXPECT_EQ(quantile({1, 2, 3, 1000}, 0.99), 1000);
  EXPECT_EQ(mean({1, 2, 3, 6}), 3);
  EXPECT_DOUBLE_EQ(*speedup(100.0, 25.0), 4.0);
  EXPECT_FALSE(speedup(std::nullopt, 25.0).has_value());
  EXPECT_THROW(quantile({}, 0.5), std::invalid_argument);
}

TEST(Bench, SmokeRunOnTwoSyntheticFramesWithEveryEngine) {
  const std::string base = ::testing::TempDir() + "fpps_bench_" + std::to_string(::getpid());
  const std::string json = base + ".json", md = base + ".md";
  const auto r = test::runCli("bench --synthetic-frames 2 --json " + json + " --markdown " + md);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto records = nlohmann::json::parse(test::slurp(json));
  const std::string table = test::slurp(md);
  std::vector<std::string> engines = test::runnableBackends();
#ifdef FPPS_TEST_HAVE_PCL
  engines.push_back("pcl");
#endif
  for (const auto& e : engines) {
    bool found = false;
    for (const auto& rec : records)
      if (rec["engine"] == e) {
        found = true;
        for (const char* k : {"sequence", "pairs", "median_ms", "p99_ms", "max_ms", "prep_ms", "iterations_mean",
                              "rmse_mean", "speedup_vs_pcl", "trans_err_mean_m", "rot_err_mean_deg"})
          EXPECT_TRUE(rec.contains(k)) << e << " lacks " << k;
        EXPECT_EQ(rec["pairs"], 1);
        EXPECT_TRUE(rec["p99_ms"].is_null()) << "no 99th percentile of one pair";
        EXPECT_EQ(rec["max_ms"], rec["median_ms"]);
        EXPECT_GT(rec["median_ms"].get<double>(), 0);
      }
    EXPECT_TRUE(found) << e;
    EXPECT_NE(table.find("| " + e + " |"), std::string::npos) << e;
  }
  EXPECT_NE(table.find("## Latency per frame"), std::string::npos);
  EXPECT_NE(table.find("| n/a | "), std::string::npos) << "p99 of one pair: n/a";
  EXPECT_NE(table.find("## Accuracy"), std::string::npos);
  EXPECT_NE(table.find("machine:"), std::string::npos);
  EXPECT_EQ(test::runCli("bench --engines nosuch --synthetic-frames 2").status, 1);
}

#ifdef FPPS_TEST_HAVE_PCL
// PCL's ICP in double beside PCL's own (float), and every stop decision
// apart from PCL's reported with each side's criterion at the earlier count:
// <= 1 for the side that stopped there, > 1 for the other. Which pairs
// differ is PCL's float rounding on this CPU (pair 6 takes 27 and 28
// iterations in float and double on a Zen 3, 28 and 28 on a Zen 5, where
// cpu stops one iteration after PCL on pair 22): 29 pairs give rows on both.
TEST(Bench, PclInDoubleAndTheStopDecisionsApartFromPcls) {
  const auto r = test::runCli("bench --engines pcl,pcl-double,cpu --synthetic-frames 30");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("PCL 1.13 IterativeClosestPoint in double (Scalar = double)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("## Against PCL in double"), std::string::npos) << r.out;
  const std::size_t table = r.out.find("## Stop decisions apart from PCL's");
  ASSERT_NE(table, std::string::npos) << r.out;
  std::istringstream lines(r.out.substr(table));
  int rows = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| 00 | ", 0) != 0) continue;
    std::istringstream row(line.substr(7));
    int pair = 0, pcl_iterations = 0, engine_iterations = 0;
    double pcl_criterion = 0, engine_criterion = 0;
    std::string engine;
    char bar = 0;
    row >> pair >> bar >> engine >> bar >> pcl_iterations >> bar >> engine_iterations >> bar >> pcl_criterion >> bar >>
        engine_criterion;
    ASSERT_TRUE(row) << line;
    ++rows;
    ASSERT_NE(pcl_iterations, engine_iterations) << line;
    const bool pcl_stopped_first = pcl_iterations < engine_iterations;
    EXPECT_LE(pcl_stopped_first ? pcl_criterion : engine_criterion, 1.0) << line;
    EXPECT_GT(pcl_stopped_first ? engine_criterion : pcl_criterion, 1.0) << line;
  }
  EXPECT_GE(rows, 1) << "no stop decision apart from PCL's in 29 pairs: nothing was checked\n" << r.out;
}
#endif

// --profile: each fpps engine's phases add up to no more than its frame
// time, the cpu backend counts every query of every iteration, flann counts
// none; without the flag there is no profile.
TEST(Bench, ProfileSplitsEachFrameIntoPhasesAndCountsTheQueries) {
  const std::string base = ::testing::TempDir() + "fpps_bench_profile_" + std::to_string(::getpid());
  const std::string json = base + ".json", md = base + ".md";
  const std::string csv = base + ".csv";
  const auto r = test::runCli("bench --synthetic-frames 3 --engines cpu,flann --sample 1000 --profile --json " + json +
                              " --markdown " + md + " --csv " + csv);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto records = nlohmann::json::parse(test::slurp(json));
  ASSERT_EQ(records.size(), 2u);
  for (const auto& rec : records) {
    ASSERT_TRUE(rec.contains("profile")) << rec["engine"];
    const auto& p = rec["profile"];
    double phases = 0;
    for (const char* k :
         {"input_ms", "target_ms", "source_ms", "search_prep_ms", "normals_ms", "search_ms", "solve_ms"}) {
      EXPECT_GE(p[k].get<double>(), 0.0) << k;
      phases += p[k].get<double>();
    }
    EXPECT_GT(p["search_ms"].get<double>(), 0.0);
    // The frame is the bench's own measurement of each pair (its CSV rows, one run each), and the
    // phases, each timed on its own inside align, fit in it: a phase counted twice would not.
    std::istringstream rows(test::slurp(csv));
    double csv_ms = 0;
    int pairs = 0;
    for (std::string line; std::getline(rows, line);) {
      std::vector<std::string> f;
      std::istringstream fields(line);
      for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
      if (f.size() > 3 && f[2] == rec["engine"].get<std::string>()) csv_ms += std::stod(f[3]), ++pairs;
    }
    ASSERT_EQ(pairs, 2);
    EXPECT_NEAR(p["frame_ms"].get<double>(), csv_ms / pairs, 1e-4 * csv_ms) << rec["engine"];  // CSV: 6 digits
    EXPECT_LE(phases, p["frame_ms"].get<double>()) << rec["engine"];
    EXPECT_EQ(p["iterations"].get<double>(), rec["iterations_mean"].get<double>());
    const double queries = p["queries"].get<double>();
    if (rec["engine"] == "cpu") {
      EXPECT_EQ(queries, 1000 * p["iterations"].get<double>());
      EXPECT_GT(p["candidates"].get<double>(), 0.0);
    } else {
      EXPECT_EQ(queries, 0.0);
    }
  }
  const std::string table = test::slurp(md);
  EXPECT_NE(table.find("## Where the time goes"), std::string::npos);
  EXPECT_NE(table.find("| cpu | "), std::string::npos);

  ASSERT_EQ(test::runCli("bench --synthetic-frames 2 --engines cpu --json " + json).status, 0);
  EXPECT_FALSE(nlohmann::json::parse(test::slurp(json))[0].contains("profile"));
}

// --dense: three scans merged as target, a whole cropped scan as source;
// every engine registers the same (saved) clouds to the same answer.
// --duplicates N: each engine also registers the pair with N points at the
// origin appended to both clouds, as its own row; the repeats move the
// registration (they are inliers), so the rows differ in RMSE.
TEST(Bench, DuplicatesRunEachEngineBesideThePairWithRepeats) {
  const std::string json = ::testing::TempDir() + "fpps_bench_dup_" + std::to_string(::getpid()) + ".json";
  const auto r =
      test::runCli("bench --synthetic-frames 2 --engines cpu,flann --sample 1000 --duplicates 3000 --json " + json);
  ASSERT_EQ(r.status, 0) << r.err;
  std::map<std::string, nlohmann::json> by_engine;
  for (const auto& rec : nlohmann::json::parse(test::slurp(json))) by_engine[rec["engine"]] = rec;
  for (const std::string e : {"cpu", "flann"}) {
    ASSERT_TRUE(by_engine.count(e) && by_engine.count(e + " + 3000 at (0,0,0)")) << r.out;
    EXPECT_NE(by_engine[e]["rmse_mean"], by_engine[e + " + 3000 at (0,0,0)"]["rmse_mean"]) << e;
  }
  EXPECT_EQ(by_engine["cpu + 3000 at (0,0,0)"]["rmse_mean"], by_engine["flann + 3000 at (0,0,0)"]["rmse_mean"]);
}

TEST(Bench, DenseCaseMergesScansAndSavesThePairs) {
  const std::string base = ::testing::TempDir() + "fpps_bench_dense_" + std::to_string(::getpid());
  const std::string json = base + ".json", pairs = base + "_pairs";
  const auto r =
      test::runCli("bench --synthetic-frames 4 --engines cpu,flann --dense --json " + json + " --save-pairs " + pairs);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("dense case"), std::string::npos);
  const auto records = nlohmann::json::parse(test::slurp(json));
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0]["pairs"], 1) << "frames 2 -> 3 only: the first two lend their scans";
  EXPECT_EQ(records[0]["iterations_mean"], records[1]["iterations_mean"]);
  EXPECT_EQ(records[0]["rmse_mean"], records[1]["rmse_mean"]);
  const std::string dir = pairs + "/" + records[0]["sequence"].get<std::string>() + "/";
  const PointCloud target = readCloud(dir + "000002_target.bin"), source = readCloud(dir + "000002_source.bin");
  EXPECT_GT(target.size(), 2 * source.size()) << "three scans against one";
  for (const PointCloud* c : {&target, &source})
    for (std::size_t i = 0; i < c->size(); ++i) {
      const Eigen::Vector3f p = c->point(i);
      ASSERT_TRUE(std::abs(p.x()) <= 20 && std::abs(p.y()) <= 30 && p.z() >= -3 && p.z() <= 9) << i;
    }
}

}  // namespace
}  // namespace fpps
