#include "fpps/convergence.h"

#include <cmath>
#include <iterator>

namespace fpps {

namespace {

// Each stop reason's key (snake_case, for Python and files) and its prose, in the enum's order.
struct StopReasonNames {
  const char* key;
  const char* text;
};
constexpr StopReasonNames kStopReasons[] = {
    {"not_started", "not started"},
    {"not_converged", "not converged"},
    {"max_iterations", "maximum iterations reached"},
    {"transformation", "transformation epsilon reached"},
    {"absolute_mse", "absolute MSE change below 1e-12"},
    {"relative_mse", "relative MSE change below euclidean fitness epsilon"},
    {"not_enough_correspondences", "fewer than 3 correspondences"},
    {"degenerate", "degenerate correspondences (collinear or coincident)"},
    {"alternating", "alternating between two poses"},
};

static_assert(std::size(kStopReasons) == std::size_t(StopReason::Alternating) + 1, "a stop reason without its names");

const StopReasonNames* namesOf(StopReason r) {
  const auto i = std::size_t(r);
  return i < std::size(kStopReasons) ? &kStopReasons[i] : nullptr;
}

}  // namespace

std::string toString(StopReason r) {
  const StopReasonNames* n = namesOf(r);
  return n ? n->text : "unknown";
}

std::string stopReasonKey(StopReason r) {
  const StopReasonNames* n = namesOf(r);
  return n ? n->key : "unknown";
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
