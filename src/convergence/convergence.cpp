#include "fpps/convergence.h"

#include <cmath>

namespace fpps {

std::string toString(StopReason r) {
  switch (r) {
    case StopReason::NotStarted:
      return "not started";
    case StopReason::NotConverged:
      return "not converged";
    case StopReason::MaxIterations:
      return "maximum iterations reached";
    case StopReason::Transformation:
      return "transformation epsilon reached";
    case StopReason::AbsoluteMse:
      return "absolute MSE change below 1e-12";
    case StopReason::RelativeMse:
      return "relative MSE change below euclidean fitness epsilon";
    case StopReason::NotEnoughCorrespondences:
      return "fewer than 3 correspondences";
    case StopReason::Degenerate:
      return "degenerate correspondences (collinear or coincident)";
    case StopReason::Alternating:
      return "alternating between two poses";
  }
  return "unknown";
}

bool isConverged(StopReason r) {
  return r == StopReason::MaxIterations || r == StopReason::Transformation || r == StopReason::AbsoluteMse ||
         r == StopReason::RelativeMse || r == StopReason::Alternating;
}

ConvergenceCriteria ConvergenceCriteria::fromIcpParameters(int max_iterations, double transformation_epsilon,
                                                           double rotation_epsilon, double euclidean_fitness_epsilon,
                                                           bool alternation) {
  ConvergenceCriteria c;
  c.max_iterations = max_iterations;
  c.translation_threshold = transformation_epsilon;
  c.rotation_threshold = rotationThreshold(rotation_epsilon, transformation_epsilon);
  c.relative_mse = euclidean_fitness_epsilon;
  c.alternation = alternation;
  return c;
}

bool ConvergenceCheck::passes(const Eigen::Matrix4d& delta) const {
  // In float, as PCL 1.13's DefaultConvergenceCriteria<float> sums them: its
  // cosine reads 1 for any rotation below ~0.02 degrees (float's resolution).
  const Eigen::Matrix4f d = delta.cast<float>();
  const double cos_angle = 0.5 * (d(0, 0) + d(1, 1) + d(2, 2) - 1.0f);
  const double translation_sq = d(0, 3) * d(0, 3) + d(1, 3) * d(1, 3) + d(2, 3) * d(2, 3);
  return cos_angle >= c_.rotation_threshold && translation_sq <= c_.translation_threshold;
}

StopReason ConvergenceCheck::update(int iteration, const Eigen::Matrix4d& delta, double mse) {
  if (iteration >= c_.max_iterations) return StopReason::MaxIterations;
  if (passes(delta)) return StopReason::Transformation;
  const bool alternating = c_.alternation && iteration >= 2 && passes(delta * previous_delta_);
  previous_delta_ = delta;

  const double change = std::fabs(mse - previous_mse_);
  StopReason r = StopReason::NotConverged;
  if (change < c_.absolute_mse)
    r = StopReason::AbsoluteMse;
  else if (change / previous_mse_ < c_.relative_mse)
    r = StopReason::RelativeMse;
  else if (alternating)
    r = StopReason::Alternating;
  previous_mse_ = mse;
  return r;
}

}  // namespace fpps
