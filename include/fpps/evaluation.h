#pragma once
// Trajectory accuracy: KITTI's odometry metric as its development kit
// computes it, absolute trajectory error and per-frame relative pose error.
#include <string>
#include <vector>

#include "fpps/sequence.h"

namespace fpps {

struct KittiMetric {
  double translation_percent = 0;  // mean translational error, % of distance travelled
  double rotation_deg_per_m = 0;   // mean rotational error, degrees per metre
  std::size_t segments = 0;        // subsequences averaged (0: the sequence is too short)
  std::vector<double> lengths;     // the subsequence lengths used (m)
};

// The devkit's evaluation: every 10th frame starts a subsequence of each
// length (m, along the ground-truth path); errors are those of the relative
// pose from its first to its last frame, divided by the length. KITTI uses
// 100, 200, ..., 800 m.
KittiMetric kittiOdometryError(const Trajectory& estimate, const Trajectory& ground_truth,
                               const std::vector<double>& lengths);
// 100..800 m when the path is long enough for them, else 10..50 m.
std::vector<double> defaultSegmentLengths(const Trajectory& ground_truth);

// Root mean square of the position differences; both trajectories are
// expressed relative to their own first pose first.
double absoluteTrajectoryError(const Trajectory& estimate, const Trajectory& ground_truth);

struct FrameError {
  double translation_m, rotation_deg;
};
// Error of each frame-to-frame motion (frame i to i+1).
std::vector<FrameError> relativePoseErrors(const Trajectory& estimate, const Trajectory& ground_truth);

// Rotation angle of a rigid transform, in degrees.
double rotationAngleDeg(const Pose& T);

struct NamedTrajectory {
  std::string name;  // the legend's entry
  Trajectory poses;
};
// An SVG a person can read: the top view of every trajectory and the ground
// truth (KITTI's x-z plane, equal scale, axes in metres, a legend), and beneath
// it each estimate's per-frame translation error (cm) by frame. Drawn over the
// frames every estimate has.
std::string trajectoryPlotSvg(const std::vector<NamedTrajectory>& estimates, const Trajectory& ground_truth,
                              const std::string& title);

}  // namespace fpps
