#pragma once
// The odometry's local map (KISS-ICP's design): world-frame points in voxels
// of a fixed size, at most `points_per_voxel` each, and only voxels within
// `radius` of the vehicle, so its size stays bounded however long the drive.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

class VoxelIndex;  // src/map/voxel_index.h

struct LocalMapOptions {
  // Measured best on the 154-frame KITTI raw drive and seq 07 (docs/odometry.md): small
  // voxels of few points keep the map's surfaces thin; 1 m voxels of 10
  // points (KISS-ICP-like) drift more and miss 1 cm on seq 07.
  double voxel_size = 0.3;           // m
  std::size_t points_per_voxel = 2;  // a voxel takes no more once it has these
  double radius = 100.0;             // m; voxels whose first point is farther from the vehicle are dropped
};

class LocalMap {
 public:
  explicit LocalMap(const LocalMapOptions& options = {});
  ~LocalMap();
  LocalMap(LocalMap&&) noexcept;
  LocalMap& operator=(LocalMap&&) noexcept;
  // Adds world-frame points (a voxel keeps its first points), then drops the
  // voxels beyond the radius from `position`.
  void update(const PointCloud& world_points, const Eigen::Vector3d& position);
  void clear();
  // Every point, voxel after voxel (the same updates give the same order).
  PointCloud points() const;
  void points(PointCloud& out) const;  // the same, in out's memory
  std::size_t size() const;
  std::size_t voxels() const { return keys_.size(); }
  bool empty() const { return keys_.empty(); }
  const LocalMapOptions& options() const { return o_; }

 private:
  using Key = std::uint64_t;  // three 21-bit voxel coordinates
  Key key(const float* p) const;
  void eraseVoxel(std::size_t v);
  LocalMapOptions o_;
  // Voxels stored densely (points() is one linear pass): voxel v's points are
  // xyz_[3 * points_per_voxel * v ...], count_[v] of them; index_ finds v.
  std::unique_ptr<VoxelIndex> index_;
  std::vector<Key> keys_;
  std::vector<std::uint32_t> count_;
  std::vector<float> xyz_;
};

// One point per voxel of `size` (the first one met, in input order).
PointCloud voxelDownsample(const PointCloud& cloud, double size);

}  // namespace fpps
