#pragma once
// PCL 1.13's DefaultConvergenceCriteria, as IterativeClosestPoint configures it.
#include <Eigen/Core>
#include <string>

namespace fpps {

enum class StopReason {
  NotStarted,
  NotConverged,              // still iterating
  MaxIterations,             // the iteration cap was reached (counts as converged, as in PCL)
  Transformation,            // the increment was below the translation and rotation thresholds
  AbsoluteMse,               // the MSE changed by less than 1e-12
  RelativeMse,               // the MSE changed by less than the Euclidean fitness epsilon (relative)
  NotEnoughCorrespondences,  // fewer than 3 correspondences: not converged
  Degenerate,                // correspondences (nearly) collinear: rotation undetermined, not converged
  Alternating,               // the last two increments undo each other (a 2-cycle; where asked for)
};

std::string toString(StopReason r);       // prose: "transformation epsilon reached"
std::string stopReasonKey(StopReason r);  // snake_case, Python's and files': "transformation"

// The rotation test's cosine: PCL 1.13's (icp.hpp L159-162), where a rotation
// epsilon of 0 means 1 - transformation epsilon.
inline double rotationThreshold(double rotation_epsilon, double transformation_epsilon) {
  return rotation_epsilon > 0 ? rotation_epsilon : 1.0 - transformation_epsilon;
}
// True for the reasons PCL reports as hasConverged() == true.
bool isConverged(StopReason r);

struct ConvergenceCriteria {
  int max_iterations = 10;
  double translation_threshold = 0.0;               // compared with |dt|^2 (PCL's transformation epsilon)
  double rotation_threshold = 1.0;                  // compared with cos(angle) of the increment
  double relative_mse = -1.79769313486231570e+308;  // off by default, as PCL
  double absolute_mse = 1e-12;                      // always on in PCL
  // Also stop where the last two increments together pass the transformation
  // test: a correspondence at the max distance goes in and out, and the pose
  // alternates between two poses, which PCL iterates to max_iterations.
  bool alternation = false;

  // PCL 1.13 IterativeClosestPoint's mapping of its parameters.
  static ConvergenceCriteria fromIcpParameters(int max_iterations, double transformation_epsilon,
                                               double rotation_epsilon, double euclidean_fitness_epsilon,
                                               bool alternation = false);
};

class ConvergenceCheck {
 public:
  explicit ConvergenceCheck(const ConvergenceCriteria& c) : c_(c) {}
  // After `iteration` updates (1-based) with increment `delta` estimated from
  // correspondences whose mean squared distance (before the update) was `mse`.
  StopReason update(int iteration, const Eigen::Matrix4d& delta, double mse);

 private:
  bool passes(const Eigen::Matrix4d& delta) const;  // the transformation test

  ConvergenceCriteria c_;
  Eigen::Matrix4d previous_delta_ = Eigen::Matrix4d::Identity();
  double previous_mse_ = 1.79769313486231570e+308;  // DBL_MAX: neither MSE test fires first
};

}  // namespace fpps
