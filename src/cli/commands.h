#pragma once
// The verbs of the fpps command-line tool. Each registers its options on a
// CLI11 subcommand and returns the process exit code when run.
#include <CLI/CLI.hpp>
#include <functional>

#include "fpps/backend.h"
#include "fpps/icp.h"
#include "fpps/icp_settings.h"
#include "fpps/sequence.h"

namespace fpps::cli {

using Runner = std::function<int()>;
struct Verb {
  CLI::App* command;
  Runner run;
};

// ICP parameters shared by align, odometry, localize and bench: the
// settings (their defaults in icp_settings.h), the backend and its options.
struct IcpFlags : IcpSettings {
  explicit IcpFlags(const IcpSettings& defaults = {}) : IcpSettings(defaults) {}
  std::string backend = defaultBackendName();
  BackendOptions options;
  void add(CLI::App& app);
  void apply(IterativeClosestPoint& icp) const;
};

Verb addAlign(CLI::App& app);
Verb addDevices(CLI::App& app);
Verb addSynth(CLI::App& app);
Verb addOdometry(CLI::App& app);
Verb addEval(CLI::App& app);
Verb addBench(CLI::App& app);
Verb addFpgaModel(CLI::App& app);
Verb addMap(CLI::App& app);
Verb addLocalize(CLI::App& app);

// fpps bench --sweep (bench_sweep.cpp).
int runSweep(const IcpFlags& flags, const std::vector<std::string>& engines, const std::string& csv_path,
             const std::string& svg_path);

// KITTI metric, ATE and mean RPE of `est` against `gt`, as lines of text.
void printAccuracy(const Trajectory& est, const Trajectory& gt, std::ostream& out);

// Milliseconds since `start` on the steady clock.
double millisecondsSince(std::chrono::steady_clock::time_point start);

}  // namespace fpps::cli
