// fpps eval: a trajectory against ground truth, KITTI's metric and a plot.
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
  auto est = std::make_shared<std::string>(), gt = std::make_shared<std::string>(),
       plot = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("eval", "evaluate poses against ground truth (KITTI metric, ATE, RPE)");
  cmd->add_option("--poses", *est, "estimated poses (KITTI format, or TUM with .tum)")->required();
  cmd->add_option("--gt", *gt, "ground-truth poses (KITTI format, or TUM with .tum)")->required();
  cmd->add_option("--plot", *plot, "write an SVG: top view and per-frame error");
  return {cmd, [=]() {
            const Trajectory e = readPoses(*est), g = readPoses(*gt);
            printAccuracy(e, g, std::cout);
            if (!plot->empty()) {
              std::ofstream(*plot) << trajectoryPlotSvg(e, g, "fpps: " + *est);
              std::cout << "plot written to " << *plot << "\n";
            }
            return 0;
          }};
}

}  // namespace fpps::cli
