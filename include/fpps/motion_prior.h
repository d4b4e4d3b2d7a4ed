#pragma once
// A motion prior: poses from another source (IMU, wheels, GNSS, a previous
// run) that predict each frame's motion in place of constant velocity. A
// KITTI poses file gives one pose a frame; a TUM file gives timestamped
// poses, interpolated at the scans' times. Both are camera-frame poses as
// fpps writes them (P = Tr V Tr^-1).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "fpps/sequence.h"

namespace fpps {

// The pose s of the way from a to b (0 <= s <= 1): rotation by slerp,
// translation linear.
Pose interpolate(const Pose& a, const Pose& b, double s);
// The motion s times as far (0 <= s <= 1): interpolate(identity, motion, s).
Pose scaledMotion(const Pose& motion, double s);

class MotionPrior {
 public:
  // Reads `path` (12 numbers a line: KITTI; 8: TUM); IoError naming it when malformed.
  static MotionPrior read(const std::string& path, const Eigen::Matrix4d& velo_to_cam);
  MotionPrior(Trajectory poses, std::vector<double> times, const Eigen::Matrix4d& velo_to_cam, std::string name);

  // The Velodyne's motion from frame i-1 (at t_previous) to frame i (at t),
  // mapping frame i's points into frame i-1's: inv(Tr) inv(P_{i-1}) P_i Tr.
  // Timestamped poses are interpolated at the times (which must be given and
  // within the poses' span); others are taken by frame index. IoError when
  // the prior does not cover the frame.
  Pose motion(std::size_t i, std::optional<double> t_previous, std::optional<double> t) const;
  bool timestamped() const { return !times_.empty(); }

 private:
  Pose at(std::size_t i, std::optional<double> t) const;
  Trajectory poses_;
  std::vector<double> times_;
  Eigen::Matrix4d tr_, tr_inverse_;
  std::string name_;
};

}  // namespace fpps
