#pragma once
// Frame-to-frame LiDAR odometry on any backend: frame i+1, sampled, against
// the full frame i, chained into a trajectory.
#include <functional>
#include <limits>

#include "fpps/icp.h"
#include "fpps/sequence.h"

namespace fpps {

struct OdometryOptions {
  std::size_t sample = 4096;                                              // source points per frame (0: all)
  bool constant_velocity = false;                                         // initial guess: the previous frame's motion
  std::size_t first = 0, last = std::numeric_limits<std::size_t>::max();  // frames [first, last]
};

struct FrameResult {
  std::size_t frame;  // the source frame (i + 1)
  double latency_ms;  // the align call, target preparation included
  int iterations;
  bool converged;
  double fitness;  // PCL's getFitnessScore()
  double rmse;     // inlier RMSE within the max correspondence distance (the paper's RMSE)
  Pose motion;     // maps frame i+1's points into frame i
};

struct OdometryResult {
  Trajectory velodyne_poses;  // world <- Velodyne, starting at the identity
  std::vector<FrameResult> frames;
};

// `icp` carries the backend and ICP settings; `progress(done, total)` is
// called after each frame. Throws on unreadable scans and failed alignments
// (fewer than 3 correspondences, degenerate): odometry cannot continue then.
OdometryResult runOdometry(const Sequence& sequence, IterativeClosestPoint& icp, const OdometryOptions& options,
                           const std::function<void(std::size_t, std::size_t)>& progress = {});

// Velodyne poses to KITTI camera poses P = Tr V Tr^-1, anchored at `first`
// (the ground truth's first camera pose, or the identity).
Trajectory toCameraPoses(const Trajectory& velodyne, const Eigen::Matrix4d& velo_to_cam, const Pose& first);

}  // namespace fpps
