// fpps bench: the paper's evaluation, every engine side by side in one
// process, interleaved pair by pair so machine drift hits all of them alike.
#include <stdlib.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "bench_decisions.h"
#include "bench_pairs.h"
#include "bench_plot.h"
#include "bench_profile.h"
#include "bench_stats.h"
#include "cli_support.h"
#include "commands.h"
#include "fpps/evaluation.h"
#include "fpps/io.h"
#include "fpps/odometry.h"
#include "fpps/sampling.h"
#include "fpps/synthetic_lidar.h"
#include "pcl_baseline.h"
#include "validators.h"

namespace fpps::cli {
namespace {

struct BenchFlags {
  std::string dir, engines, frames, markdown, json, csv, plot, from, sweep_prefix = "fpps-sweep", save_pairs;
  bool sweep = false, profile = false;
  int repeats = 1;
  bool full = false, constant_velocity = false, dense = false;
  SequenceOptions sequence;
  std::size_t sample = kPaperSample, synthetic_frames = 10, repeats_at_origin = 0;
  IcpFlags icp;
};

struct Run {
  double ms, prep_ms;
  int iterations;
  double rmse;
  Eigen::Matrix4f T;
  double input_ms = NAN;  // fpps: setInputTarget/Source (finiteness survey), timed with the frame
  AlignProfile profile;   // fpps only
};

// One engine: PCL's ICP, or fpps on one backend (and OpenCL search).
class Engine {
 public:
  // `label` names it in the tables (default: `name`).
  Engine(const std::string& name, const IcpFlags& flags, const std::string& label = "")
      : name_(label.empty() ? name : label), flags_(flags) {
    if (name == "pcl" || name == "pcl-double") {
      pcl_in_double_ = name == "pcl-double";
      return;
    }
    BackendOptions o = flags.options;
    std::string backend = name;
    if (name == "opencl-brute") {
      backend = "opencl";
      o.search = "brute";
    } else if (name == "opencl") {
      o.search = "grid";
    }
    icp_ = std::make_unique<IterativeClosestPoint>(backend, o);
    flags.apply(*icp_);
    icp_->hardwareInitialize();
  }
  const std::string& name() const { return name_; }
  // The k-th step of a run capped at k iterations (the same run up to there).
  Eigen::Matrix4f stepAt(const std::shared_ptr<const PointCloud>& source,
                         const std::shared_ptr<const PointCloud>& target, const Eigen::Matrix4f& guess, int k) {
    if (!icp_)
      return runPclIcp(*source, *target, guess, k, flags_.max_correspondence_distance, flags_.transformation_epsilon,
                       plane() ? flags_.normals.radius : 0.0, pcl_in_double_, gicpNeighbors())
          .last_step;
    icp_->setMaximumIterations(k);
    run(source, target, guess);
    icp_->setMaximumIterations(flags_.max_iterations);
    return icp_->getLastIncrementalTransformation();
  }
  std::string description() const {
    if (icp_) return icp_->backend().description();
    const std::string scalar = pcl_in_double_ ? " in double (Scalar = double)" : "";
    if (gicpNeighbors())
      return "PCL 1.13 GeneralizedIterativeClosestPoint (" + std::to_string(gicpNeighbors()) + " neighbours)" + scalar;
    return plane() ? "PCL 1.13 NormalEstimation (radius " + std::to_string(flags_.normals.radius) +
                         " m) + IterativeClosestPointWithNormals (point-to-plane LLS)" + scalar
                   : "PCL 1.13 IterativeClosestPoint" + scalar;
  }

  // Both libraries get the clouds as a PCL user hands them over: shared,
  // not copied (PCL's ConstPtr; its clouds are converted before its timer).
  Run run(const std::shared_ptr<const PointCloud>& source, const std::shared_ptr<const PointCloud>& target,
          const Eigen::Matrix4f& guess) {
    if (!icp_) {
      const PclRun p = runPclIcp(*source, *target, guess, flags_.max_iterations, flags_.max_correspondence_distance,
                                 flags_.transformation_epsilon, plane() ? flags_.normals.radius : 0.0, pcl_in_double_,
                                 gicpNeighbors());
      return {p.align_ms, p.prep_ms, p.iterations, p.rmse, p.transform, NAN, {}};
    }
    const auto t0 = std::chrono::steady_clock::now();
    icp_->setInputTarget(target);
    icp_->setInputSource(source);
    icp_->setTransformationMatrix(guess);
    const double input_ms = millisecondsSince(t0);
    const Eigen::Matrix4f T = icp_->align();
    const double ms = millisecondsSince(t0);
    const AlignProfile profile = icp_->getLastProfile();
    return {ms,
            input_ms + profile.preparationMs(),
            icp_->getIterations(),
            std::sqrt(icp_->getFitnessScore(flags_.max_correspondence_distance * flags_.max_correspondence_distance)),
            T,
            input_ms,
            profile};
  }

 private:
  bool plane() const { return flags_.method == Method::PointToPlane; }
  int gicpNeighbors() const { return flags_.method == Method::Gicp ? flags_.gicp.neighbors : 0; }
  std::string name_;
  IcpFlags flags_;
  bool pcl_in_double_ = false;
  std::unique_ptr<IterativeClosestPoint> icp_;
};

struct Series {  // one engine on one sequence
  std::vector<double> ms, prep, iterations, rmse, trans_err, rot_err;
  ProfileSums profile;  // fpps engines: each pair's last run
};

std::vector<std::string> engineNames(const std::string& list) {
  std::vector<std::string> names;
  if (list.empty()) {
    if (pclAvailable()) names.push_back("pcl");
    for (const auto& b : availableBackends())
      if (b != "xrt") names.push_back(b);  // the card, only when asked for
    if (names.back() == "opencl") names.push_back("opencl-brute");
    return names;
  }
  std::stringstream in(list);
  for (std::string n; std::getline(in, n, ',');) {
    if ((n == "pcl" || n == "pcl-double") && !pclAvailable())
      throw std::invalid_argument("fpps: engine '" + n + "' needs a build with PCL");
    names.push_back(n);
  }
  return names;
}

std::string machine() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

std::string energyNote() {
  std::ifstream rapl("/sys/class/powercap/intel-rapl:0/energy_uj");
  return rapl ? "RAPL present (energy per frame not yet reported)"
              : "not available: this machine exposes no RAPL powercap counters";
}

// "n/a" where there is no value (NaN).
std::string fixedOrNa(double v, int digits) {
  return std::isnan(v) ? "n/a" : fixed(v, digits);
}

using Results = std::map<std::pair<std::string, std::string>, Series>;  // by (sequence, engine)

std::vector<Engine> makeEngines(const BenchFlags& f, const std::string& repeated) {
  std::vector<Engine> engines;
  for (const auto& n : engineNames(f.engines)) {
    engines.emplace_back(n, f.icp);
    if (f.repeats_at_origin) engines.emplace_back(n, f.icp, n + repeated);  // the same pair with the repeats
  }
  return engines;
}

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::shared_ptr<const PointCloud> withPointsAtOrigin(const PointCloud& c, std::size_t count) {
  auto out = std::make_shared<PointCloud>(c);
  for (std::size_t k = 0; k < count; ++k) out->push_back(0, 0, 0);
  return out;
}

// One engine's runs of one pair folded into its series (medians of the
// repeats; the last run's iterations, RMSE and error), and its CSV row.
void record(Series& s, const std::vector<Run>& rs, const Sequence& seq, std::size_t i, const std::string& engine,
            std::ofstream& csv) {
  std::vector<double> ms, prep;
  for (const auto& x : rs) ms.push_back(x.ms), prep.push_back(x.prep_ms);
  const Run& final = rs.back();
  s.ms.push_back(quantile(ms, 0.5));
  s.prep.push_back(quantile(prep, 0.5));
  s.iterations.push_back(final.iterations);
  s.rmse.push_back(final.rmse);
  if (!std::isnan(final.input_ms)) s.profile.add(final.ms, final.input_ms, final.profile);
  double te = NAN, re = NAN;
  if (seq.ground_truth) {
    const Pose err = seq.groundTruthMotion(i, i + 1).inverse() * final.T.cast<double>();
    te = err.topRightCorner<3, 1>().norm();
    re = rotationAngleDeg(err);
    s.trans_err.push_back(te);
    s.rot_err.push_back(re);
  }
  if (csv.is_open())
    csv << seq.name << "," << i << "," << engine << "," << s.ms.back() << "," << s.prep.back() << ","
        << final.iterations << "," << final.rmse << "," << te << "," << re << "\n";
}

// Every engine on every pair of every sequence, interleaved pair by pair.
// Where an engine's count differs from PCL's on a pair: both decisions at the earlier count.
void compareStops(const std::string& sequence, std::size_t i, std::vector<Engine>& engines,
                  std::map<std::string, std::vector<Run>>& runs, const std::shared_ptr<const PointCloud>& source,
                  const std::shared_ptr<const PointCloud>& target,
                  const std::map<std::string, Eigen::Matrix4f>& guesses, double epsilon,
                  std::vector<StopDecision>& decisions) {
  auto pcl = std::find_if(engines.begin(), engines.end(), [](const Engine& e) { return e.name() == "pcl"; });
  if (pcl == engines.end()) return;
  const int pcl_iterations = runs[pcl->name()].back().iterations;
  for (auto& e : engines) {
    const int iterations = runs[e.name()].back().iterations;
    if (&e == &*pcl || iterations == pcl_iterations || !guesses.count(e.name())) continue;
    const int k = std::min(iterations, pcl_iterations);
    const Eigen::Matrix4f pcl_step = pcl->stepAt(source, target, guesses.at(pcl->name()), k),
                          step = e.stepAt(source, target, guesses.at(e.name()), k);
    decisions.push_back({sequence, e.name(), i, pcl_iterations, iterations, stopCriterion(pcl_step, epsilon),
                         stopCriterion(step, epsilon),
                         double((pcl_step.topRightCorner<3, 1>() - step.topRightCorner<3, 1>()).norm())});
  }
}

Results measure(const BenchFlags& f, std::vector<Engine>& engines, const std::string& repeated,
                std::vector<std::string>& sequences, std::vector<StopDecision>& decisions) {
  std::size_t first = 0, last = std::numeric_limits<std::size_t>::max();
  parseFrameRange(f.frames, first, last);
  Results results;
  std::ofstream csv;
  if (!f.csv.empty()) {
    csv.open(f.csv);
    csv << "sequence,pair,engine,latency_ms,prep_ms,iterations,rmse,trans_err_m,rot_err_deg\n";
  }
  for (const auto& dir : findSequences(f.dir)) {
    const Sequence seq = readSequence(dir, f.sequence);
    if (!seq.ground_truth_warning.empty()) std::cerr << "fpps: warning: " << seq.ground_truth_warning << "\n";
    sequences.push_back(seq.name);
    const std::size_t end = lastFrameOf(first, last, seq, "bench");
    std::map<std::string, Eigen::Matrix4f> previous;  // per engine, for the constant-velocity guess
    for (std::size_t i = f.dense ? std::max(first, kDenseScans - 1) : first; i < end; ++i) {
      BenchPair pair = benchPair(seq, i, {f.full, f.sample, f.dense});
      if (!f.save_pairs.empty()) savePair(f.save_pairs, seq.name, i, pair);
      const auto target_repeated = withPointsAtOrigin(pair.target, f.repeats_at_origin),
                 source_repeated = withPointsAtOrigin(pair.source, f.repeats_at_origin);
      const auto target = std::make_shared<const PointCloud>(std::move(pair.target)),
                 source = std::make_shared<const PointCloud>(std::move(pair.source));
      std::map<std::string, std::vector<Run>> runs;
      std::map<std::string, Eigen::Matrix4f> guesses;  // of the engines on the pair as it is
      for (int r = 0; r < f.repeats; ++r)              // interleaved: A B C, A B C, ...
        for (auto& e : engines) {
          const Eigen::Matrix4f guess =
              f.constant_velocity && previous.count(e.name()) ? previous[e.name()] : Eigen::Matrix4f::Identity();
          const bool with_repeats = f.repeats_at_origin && endsWith(e.name(), repeated);
          if (!with_repeats) guesses[e.name()] = guess;
          runs[e.name()].push_back(with_repeats ? e.run(source_repeated, target_repeated, guess)
                                                : e.run(source, target, guess));
        }
      compareStops(seq.name, i, engines, runs, source, target, guesses, f.icp.transformation_epsilon, decisions);
      for (auto& e : engines) {
        record(results[{seq.name, e.name()}], runs[e.name()], seq, i, e.name(), csv);
        previous[e.name()] = runs[e.name()].back().T;
      }
    }
  }
  return results;
}

std::string protocol(const BenchFlags& f) {
  std::ostringstream s;
  s << (f.dense
            ? "dense case: target = frames i-" + std::to_string(kDenseScans - 1) +
                  "..i merged by the ground truth, source = all of frame i+1, both cropped to 40 x 60 x 12 m "
                  "about the sensor"
            : "target = full frame i, source = " +
                  (f.full ? std::string("all points") : std::to_string(f.sample) + " sampled points") + " of frame i+1")
    << ", " << (f.constant_velocity ? "constant-velocity" : "identity") << " initial guess, " << f.icp.max_iterations
    << " iterations at most, " << f.icp.max_correspondence_distance << " m, epsilon " << f.icp.transformation_epsilon
    << ", " << f.repeats << " repeat(s) per pair (median)";
  return s.str();
}

// Pairs on which the engine took PCL's own iteration count ("k/n"), where
// PCL ran on the same pairs.
std::string sameIterationsAsPcl(const Series& s, const Series* pcl) {
  if (!pcl || pcl->iterations.size() != s.iterations.size()) return "n/a";
  std::size_t same = 0;
  for (std::size_t i = 0; i < s.iterations.size(); ++i) same += s.iterations[i] == pcl->iterations[i];
  return std::to_string(same) + "/" + std::to_string(s.iterations.size());
}

// With pcl-double beside pcl: how often each engine takes the count of PCL
// computing in double, beside how often PCL in float does.
std::string againstPclInDouble(const std::vector<Engine>& engines, Results& results,
                               const std::vector<std::string>& sequences) {
  std::ostringstream md;
  for (const auto& seq : sequences) {
    if (!results.count({seq, "pcl-double"})) continue;
    if (md.tellp() == 0)
      md << "\n## Against PCL in double\n\n| sequence | engine | pairs with PCL-in-double's iterations "
            "|\n|---|---|---|\n";
    const Series& reference = results[{seq, "pcl-double"}];
    for (const auto& e : engines)
      if (e.name() != "pcl-double" && !results[{seq, e.name()}].ms.empty())
        md << "| " << seq << " | " << e.name() << " | " << sameIterationsAsPcl(results[{seq, e.name()}], &reference)
           << " |\n";
  }
  return md.str();
}

// The Markdown tables (printed, --markdown) and one JSON record per engine and sequence (--json, --plot).
struct Report {
  std::string markdown;
  nlohmann::json records = nlohmann::json::array();
};

Report report(const BenchFlags& f, const std::vector<Engine>& engines, Results& results,
              const std::vector<std::string>& sequences, const std::vector<StopDecision>& decisions) {
  std::ostringstream md, accuracy, profile;
  Report out;
  md << "# fpps bench\n\nmachine: " << machine() << "\n\nengines:\n";
  for (const auto& e : engines) md << "- `" << e.name() << "`: " << e.description() << "\n";
  md << "\nprotocol: " << protocol(f) << "\n\nenergy: " << energyNote()
     << "\n\n## Latency per frame (ms; target preparation included)\n\n"
     << "| sequence | pairs | engine | median | p99 (from 100 pairs) | max | preparation | iterations | speed-up vs "
        "PCL |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  profile << "\n## Where the time goes (ms per frame, mean of each pair's last run)\n\n"
          << "input: setInputTarget/Source (finiteness survey); target, source, search prep, normals: align()'s "
             "preparation; search: every iteration's transform, search and sums; solve: the estimates and "
             "convergence tests; rest: what no phase accounts for. Queries answered by a match cache, by a grid "
             "search, by a cache collection (a search may collect too), and the target points a search or "
             "collection examined (cpu backend; others do not count).\n\n"
          << ProfileSums::markdownHeader();
  accuracy << "\n## Accuracy\n\n| sequence | engine | RMSE (m) | RMSE - PCL's (m) | pairs with PCL's iterations | "
              "translation error (m) | rotation error (deg) |\n|---|---|---|---|---|---|---|\n";
  for (const auto& seq : sequences) {
    const auto pcl = results.find({seq, "pcl"});
    const Series* pcl_series = pcl != results.end() ? &pcl->second : nullptr;
    const std::optional<double> pcl_ms =
        pcl_series ? std::optional<double>(quantile(pcl_series->ms, 0.5)) : std::nullopt;
    const double pcl_rmse = pcl_series ? mean(pcl_series->rmse) : NAN;
    for (const auto& e : engines) {
      const Series& s = results[{seq, e.name()}];
      if (s.ms.empty()) continue;
      const double median = quantile(s.ms, 0.5);
      const auto up = speedup(pcl_ms, median);
      // A 99th percentile needs 100 samples; below that it would only be the maximum.
      const double p99 = s.ms.size() >= kP99Samples ? quantile(s.ms, 0.99) : NAN;
      const double max_ms = *std::max_element(s.ms.begin(), s.ms.end());
      const double min_ms = *std::min_element(s.ms.begin(), s.ms.end());
      md << "| " << seq << " | " << s.ms.size() << " | " << e.name() << " | " << fixed(median, 2) << " | "
         << fixedOrNa(p99, 2) << " | " << fixed(max_ms, 2) << " | " << fixed(quantile(s.prep, 0.5), 2) << " | "
         << fixed(mean(s.iterations), 1) << " | " << (up ? fixed(*up, 2) + "x" : "n/a") << " |\n";
      accuracy << "| " << seq << " | " << e.name() << " | " << fixed(mean(s.rmse), 4) << " | "
               << fixedOrNa(mean(s.rmse) - pcl_rmse, 5) << " | " << sameIterationsAsPcl(s, pcl_series) << " | "
               << (s.trans_err.empty() ? "n/a" : fixed(mean(s.trans_err), 4)) << " | "
               << (s.rot_err.empty() ? "n/a" : fixed(mean(s.rot_err), 4)) << " |\n";
      nlohmann::json j = {{"engine", e.name()},
                          {"description", e.description()},
                          {"sequence", seq},
                          {"pairs", s.ms.size()},
                          {"median_ms", median},
                          {"p99_ms", std::isnan(p99) ? nlohmann::json(nullptr) : nlohmann::json(p99)},
                          {"min_ms", min_ms},
                          {"max_ms", max_ms},
                          {"prep_ms", quantile(s.prep, 0.5)},
                          {"iterations_mean", mean(s.iterations)},
                          {"rmse_mean", mean(s.rmse)},
                          {"speedup_vs_pcl", up ? nlohmann::json(*up) : nlohmann::json(nullptr)},
                          {"machine", machine()}};
      if (!s.trans_err.empty()) {
        j["trans_err_mean_m"] = mean(s.trans_err);
        j["rot_err_mean_deg"] = mean(s.rot_err);
      }
      if (f.profile && !s.profile.empty()) {
        j["profile"] = s.profile.json();
        profile << s.profile.markdownRow(seq, e.name());
      }
      out.records.push_back(j);
    }
  }
  md << accuracy.str() << againstPclInDouble(engines, results, sequences);
  std::size_t compared = 0;  // engine-pair runs beside PCL's on the same clouds
  for (const auto& seq : sequences)
    for (const auto& e : engines)
      if (e.name() != "pcl" && results.count({seq, "pcl"}) &&
          !(f.repeats_at_origin && endsWith(e.name(), " at (0,0,0)")))
        compared += results[{seq, e.name()}].iterations.size();
  md << stopDecisionsMarkdown(decisions, compared);
  if (f.profile) md << profile.str();
  out.markdown = md.str();
  return out;
}

nlohmann::json readRecords(const std::string& list) {
  nlohmann::json all = nlohmann::json::array();
  std::stringstream in(list);
  for (std::string path; std::getline(in, path, ',');) {
    std::ifstream file(path);
    if (!file) throw std::invalid_argument("fpps: cannot read bench records " + path);
    nlohmann::json j;
    try {
      file >> j;
    } catch (const nlohmann::json::exception& e) {
      throw std::invalid_argument("fpps: " + path + " is not bench records (JSON): " + e.what());
    }
    if (!j.is_array()) throw std::invalid_argument("fpps: " + path + " is not a list of bench records");
    for (auto& r : j) all.push_back(r);
  }
  return all;
}

void writeOutput(const std::string& path, const std::string& content) {
  if (path.empty()) return;
  std::ofstream out(path);
  out << content;
  if (!out) throw std::runtime_error("fpps: cannot write " + path);
}

int run(BenchFlags& f) {
  if (f.sweep) {
    std::vector<std::string> engines = engineNames(f.engines);
    if (f.engines.empty()) engines.erase(std::remove(engines.begin(), engines.end(), "pcl"), engines.end());
    return runSweep(f.icp, engines, f.sweep_prefix + ".csv", f.sweep_prefix + ".svg");
  }
  if (!f.from.empty()) {  // draw what earlier runs (and peers' scripts) recorded
    if (f.plot.empty()) throw std::invalid_argument("fpps: --from draws records: give --plot FILE.svg");
    writeOutput(f.plot, benchPlotSvg(readRecords(f.from)));
    std::cout << "plot written to " << f.plot << "\n";
    return 0;
  }
  std::unique_ptr<SyntheticDataset> synthetic;
  if (f.dir.empty()) {
    synthetic = std::make_unique<SyntheticDataset>(f.synthetic_frames);
    f.dir = synthetic->root();
  }
  const std::string repeated = " + " + std::to_string(f.repeats_at_origin) + " at (0,0,0)";
  std::vector<Engine> engines = makeEngines(f, repeated);
  std::vector<std::string> sequences;
  std::vector<StopDecision> decisions;
  Results results = measure(f, engines, repeated, sequences, decisions);
  const Report r = report(f, engines, results, sequences, decisions);
  std::cout << r.markdown;
  writeOutput(f.markdown, r.markdown);
  writeOutput(f.json, r.records.dump(2) + "\n");
  if (!f.plot.empty()) writeOutput(f.plot, benchPlotSvg(r.records));
  return 0;
}

}  // namespace

Verb addBench(CLI::App& app) {
  auto f = std::make_shared<BenchFlags>();
  CLI::App* cmd = app.add_subcommand("bench", "the paper's evaluation: latency and RMSE of every engine vs PCL");
  cmd->add_option("sequence", f->dir, "KITTI dataset root, sequence directory or scan folder (none: synthetic)");
  cmd->add_option(
      "--engines", f->engines,
      "comma-separated: pcl, pcl-double (PCL's ICP in double), flann, cpu, opencl, opencl-brute (default: all but "
      "pcl-double)");
  cmd->add_option("--frames", f->frames, "A:B, the first and last frame");
  cmd->add_option("--repeats", f->repeats, "runs per pair and engine (median)")->check(Positive);
  cmd->add_option("--sample", f->sample, "source points per frame")->check(Positive);
  cmd->add_flag("--full", f->full, "use every source point instead of a sample");
  cmd->add_flag("--dense", f->dense,
                "dense case: 3 scans merged by the ground truth as target, a whole scan as source, both cropped "
                "to 40 x 60 x 12 m");
  cmd->add_option("--save-pairs", f->save_pairs, "write each pair's clouds as DIR/SEQ/NNNNNN_{target,source}.bin");
  cmd->add_flag("--velodyne-poses", f->sequence.velodyne_poses, "poses/NN.txt are Velodyne-frame poses (ignore Tr)");
  cmd->add_flag("--constant-velocity", f->constant_velocity, "initial guess: the engine's previous motion");
  cmd->add_option("--duplicates", f->repeats_at_origin,
                  "also run every engine on each pair with this many points at (0, 0, 0) appended to both clouds "
                  "(an organized driver's missing returns), beside the pair as it is");
  cmd->add_option("--synthetic-frames", f->synthetic_frames, "frames of the synthetic default sequence")
      ->check(CLI::Range(std::size_t(2), std::size_t(10000)));
  cmd->add_option("--markdown", f->markdown, "write the tables as Markdown");
  cmd->add_option("--json", f->json, "write one record per engine and sequence");
  cmd->add_option("--csv", f->csv, "write one row per pair and engine");
  cmd->add_option("--plot", f->plot, "write an SVG: each engine's latency per frame (median bar, min-max whisker)");
  cmd->add_option("--from", f->from,
                  "comma-separated --json files (fpps bench's, a peer script's) to draw with --plot instead of "
                  "running");
  cmd->add_flag("--profile", f->profile, "also report where each engine's time goes, phase by phase");
  cmd->add_flag("--sweep", f->sweep, "time iterations and frames over source and target sizes instead");
  cmd->add_option("--sweep-out", f->sweep_prefix, "--sweep writes PREFIX.csv and PREFIX.svg");
  f->icp.add(*cmd);
  return {cmd, [f]() { return run(*f); }};
}

}  // namespace fpps::cli
