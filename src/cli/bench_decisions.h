#pragma once
// Pairs on which an engine stops at another iteration than PCL's own ICP:
// the stop decision at the earlier of the two counts, each side's criterion
// against its threshold, so a decision that sits within rounding of PCL's
// threshold is reported as such rather than counted as parity or as a fault.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace fpps::cli {

// PCL 1.13's transformation test (rotation epsilon 0: 1 - epsilon as the
// cosine's threshold), as one number: max(|dt|^2, 1 - cos(angle)) of the
// step over epsilon, both summed in float as PCL sums them. The step passes
// the test iff it is <= 1.
double stopCriterion(const Eigen::Matrix4f& step, double epsilon);

struct StopDecision {
  std::string sequence, engine;
  std::size_t pair;
  int pcl_iterations, engine_iterations;
  double pcl_criterion, engine_criterion;  // stopCriterion of each side's step at the earlier count
  double steps_apart_m;                    // |t_pcl - t_engine| of those two steps
};

// The Markdown section (empty when no decision differs); `runs_compared`:
// the engine-pair runs PCL's counts were compared with.
std::string stopDecisionsMarkdown(const std::vector<StopDecision>& decisions, std::size_t runs_compared);

}  // namespace fpps::cli
