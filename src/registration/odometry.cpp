#include "fpps/odometry.h"

#include <Eigen/LU>
#include <chrono>
#include <cmath>

#include "fpps/io.h"
#include "fpps/sampling.h"

namespace fpps {

OdometryResult runOdometry(const Sequence& seq, IterativeClosestPoint& icp, const OdometryOptions& o,
                           const std::function<void(std::size_t, std::size_t)>& progress) {
  const std::size_t last = std::min(o.last, seq.scans.size() - 1);
  if (o.first >= last) throw std::invalid_argument("fpps: odometry needs at least two frames");
  OdometryResult r;
  r.velodyne_poses.push_back(Pose::Identity());
  const double max_sq = icp.getMaxCorrespondenceDistance() * icp.getMaxCorrespondenceDistance();
  Pose velocity = Pose::Identity();
  PointCloud target = readCloud(seq.scans[o.first]);
  for (std::size_t i = o.first; i < last; ++i) {
    const PointCloud next = readCloud(seq.scans[i + 1]);
    const PointCloud source = o.sample ? randomSample(finitePoints(next), o.sample, i + 1) : next;
    icp.setInputTarget(target);
    icp.setInputSource(source);
    icp.setTransformationMatrix(o.constant_velocity ? Eigen::Matrix4f(velocity.cast<float>())
                                                    : Eigen::Matrix4f::Identity());
    const auto start = std::chrono::steady_clock::now();
    const Pose motion = icp.align().cast<double>();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const StopReason why = icp.getStopReason();
    if (why == StopReason::NotEnoughCorrespondences || why == StopReason::Degenerate)
      throw std::runtime_error("fpps: odometry lost track at frame " + std::to_string(i + 1) + ": " + toString(why));
    r.frames.push_back({i + 1, ms, icp.getIterations(), icp.hasConverged(), icp.getFitnessScore(),
                        std::sqrt(icp.getFitnessScore(max_sq)), motion});
    r.velodyne_poses.push_back(r.velodyne_poses.back() * motion);
    velocity = motion;
    target = next;
    if (progress) progress(i + 1 - o.first, last - o.first);
  }
  return r;
}

Trajectory toCameraPoses(const Trajectory& velodyne, const Eigen::Matrix4d& Tr, const Pose& first) {
  Trajectory out;
  const Pose Tr_inv = Tr.inverse();
  for (const Pose& V : velodyne) out.push_back(first * Tr * V * Tr_inv);
  return out;
}

}  // namespace fpps
