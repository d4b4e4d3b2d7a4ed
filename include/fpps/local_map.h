#pragma once
// The odometry's local map (KISS-ICP's design): world-frame points in voxels
// of a fixed size, at most `points_per_voxel` each, and only voxels within
// `radius` of the vehicle, so its size stays bounded however long the drive.
#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

struct LocalMapOptions {
  double voxel_size = 1.0;            // m
  std::size_t points_per_voxel = 20;  // a voxel takes no more once it has these
  double radius = 100.0;              // m; voxels whose first point is farther from the vehicle are dropped
};

class LocalMap {
 public:
  explicit LocalMap(const LocalMapOptions& options = {});
  // Adds world-frame points (a voxel keeps its first points), then drops the
  // voxels beyond the radius from `position`.
  void update(const PointCloud& world_points, const Eigen::Vector3d& position);
  void clear() { voxels_.clear(); }
  // Every point, voxel after voxel (in a deterministic order).
  PointCloud points() const;
  std::size_t size() const;
  std::size_t voxels() const { return voxels_.size(); }
  bool empty() const { return voxels_.empty(); }
  const LocalMapOptions& options() const { return o_; }

 private:
  using Key = std::uint64_t;  // three 21-bit voxel coordinates
  Key key(const Eigen::Vector3f& p) const;
  LocalMapOptions o_;
  std::unordered_map<Key, std::vector<Eigen::Vector3f>> voxels_;
};

// One point per voxel of `size` (the first one met, in input order).
PointCloud voxelDownsample(const PointCloud& cloud, double size);

}  // namespace fpps
