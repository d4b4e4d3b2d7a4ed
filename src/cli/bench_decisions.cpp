#include "bench_decisions.h"

#include <cmath>
#include <sstream>

#include "bench_stats.h"

namespace fpps::cli {

double stopCriterion(const Eigen::Matrix4f& step, double epsilon) {
  const float cos_angle = 0.5f * (step(0, 0) + step(1, 1) + step(2, 2) - 1.0f);
  const float translation_sq = step(0, 3) * step(0, 3) + step(1, 3) * step(1, 3) + step(2, 3) * step(2, 3);
  return std::max(double(translation_sq), 1.0 - double(cos_angle)) / epsilon;
}

std::string stopDecisionsMarkdown(const std::vector<StopDecision>& decisions, std::size_t runs_compared) {
  if (decisions.empty()) return "";
  std::ostringstream md;
  md << "\n## Stop decisions apart from PCL's\n\n"
     << decisions.size() << " of " << runs_compared
     << " engine-pair runs stop at another iteration than PCL's. At the earlier count k, each side's step is "
        "judged by PCL 1.13's transformation test: criterion = max(|dt|^2, 1 - cos angle) / epsilon, and a "
        "side stops when it is <= 1. A criterion within a few per cent of 1 on either side is a decision on "
        "the edge of the threshold, where float rounding (PCL sums its moments and solves in float) decides; "
        "\"steps apart\" is how far the two k-th steps' translations differ.\n\n"
     << "| sequence | pair | engine | PCL's iterations | engine's | PCL's criterion at k | engine's at k | steps "
        "apart (um) |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& d : decisions)
    md << "| " << d.sequence << " | " << d.pair << " | " << d.engine << " | " << d.pcl_iterations << " | "
       << d.engine_iterations << " | " << fixed(d.pcl_criterion, 3) << " | " << fixed(d.engine_criterion, 3) << " | "
       << fixed(d.steps_apart_m * 1e6, 1) << " |\n";
  return md.str();
}

}  // namespace fpps::cli
