// fpps eval: a trajectory against ground truth, KITTI's metric and a plot.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "fpps/evaluation.h"
#include "fpps/io.h"

namespace fpps::cli {

namespace {
Trajectory readPoses(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".tum") == 0 ? readTumPoses(path) : readKittiPoses(path);
}
}  // namespace

void printAccuracy(const Trajectory& est, const Trajectory& gt, std::ostream& out) {
  const KittiMetric k = kittiOdometryError(est, gt, defaultSegmentLengths(gt));
  const auto rpe = relativePoseErrors(est, gt);
  double t = 0, r = 0;
  for (const auto& e : rpe) {
    t += e.translation_m;
    r += e.rotation_deg;
  }
  if (k.segments == 0)
    out << "KITTI metric: n/a (the path is shorter than the shortest subsequence, " << k.lengths.front() << " m)\n";
  else
    out << "KITTI metric over " << k.segments << " subsequences of " << k.lengths.front() << "-" << k.lengths.back()
        << " m: translation " << k.translation_percent << " %, rotation " << k.rotation_deg_per_m << " deg/m\n";
  out << "absolute trajectory error (RMSE) " << absoluteTrajectoryError(est, gt) << " m\n";
  if (rpe.empty())
    out << "relative pose error per frame: n/a (one pose)\n";
  else
    out << "relative pose error per frame: mean " << t / double(rpe.size()) << " m, " << r / double(rpe.size())
        << " deg\n";
}

Verb addEval(CLI::App& app) {
  auto est = std::make_shared<std::vector<std::string>>(), names = std::make_shared<std::vector<std::string>>();
  auto gt = std::make_shared<std::string>(), plot = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("eval", "evaluate poses against ground truth (KITTI metric, ATE, RPE)");
  cmd->add_option("--poses", *est, "estimated poses (KITTI format, or TUM with .tum); repeat to compare several")
      ->required();
  cmd->add_option("--gt", *gt, "ground-truth poses (KITTI format, or TUM with .tum)")->required();
  cmd->add_option("--name", *names, "the legend's name for each --poses, in order (default: the file's name)");
  cmd->add_option("--plot", *plot, "write an SVG: top view of every trajectory and each one's per-frame error");
  return {cmd, [=]() {
            if (!names->empty() && names->size() != est->size())
              throw std::invalid_argument("fpps: " + std::to_string(names->size()) + " --name for " +
                                          std::to_string(est->size()) + " --poses");
            const Trajectory g = readPoses(*gt);
            std::vector<NamedTrajectory> all;
            for (std::size_t k = 0; k < est->size(); ++k) {
              all.push_back({names->empty() ? std::filesystem::path((*est)[k]).stem().string() : (*names)[k],
                             readPoses((*est)[k])});
              if (est->size() > 1) std::cout << "== " << all.back().name << " (" << (*est)[k] << ")\n";
              printAccuracy(all.back().poses, g, std::cout);
            }
            if (!plot->empty()) {
              std::ofstream out(*plot);
              out << trajectoryPlotSvg(
                  all, g, "trajectories against the ground truth in " + std::filesystem::path(*gt).filename().string());
              if (!out) throw std::runtime_error("fpps: cannot write " + *plot);
              std::cout << "plot written to " << *plot << "\n";
            }
            return 0;
          }};
}

}  // namespace fpps::cli
