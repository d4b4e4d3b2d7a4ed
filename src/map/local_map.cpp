#include "fpps/local_map.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_set>

namespace fpps {

namespace {
// Voxel coordinates packed in 21 bits each (offset by 2^20): +-1e6 voxels.
std::uint64_t packVoxel(const Eigen::Vector3f& p, double inv) {
  std::uint64_t k = 0;
  for (int a = 0; a < 3; ++a) {
    const auto c = static_cast<std::int64_t>(std::floor(double(p(a)) * inv)) + (std::int64_t(1) << 20);
    k = (k << 21) | (std::uint64_t(std::clamp<std::int64_t>(c, 0, (1 << 21) - 1)));
  }
  return k;
}
}  // namespace

LocalMap::LocalMap(const LocalMapOptions& o) : o_(o) {
  if (!(o.voxel_size > 0) || !(o.radius > 0) || o.points_per_voxel == 0)
    throw std::invalid_argument("fpps: local map needs voxel size > 0, radius > 0 and points per voxel >= 1");
}

LocalMap::Key LocalMap::key(const Eigen::Vector3f& p) const {
  return packVoxel(p, 1.0 / o_.voxel_size);
}

void LocalMap::update(const PointCloud& world, const Eigen::Vector3d& position) {
  for (std::size_t i = 0; i < world.size(); ++i) {
    if (!world.isFinite(i)) continue;
    const Eigen::Vector3f p = world.point(i);
    auto& v = voxels_[key(p)];
    if (v.size() < o_.points_per_voxel) {
      if (v.empty()) v.reserve(o_.points_per_voxel);
      v.push_back(p);
    }
  }
  const double r2 = o_.radius * o_.radius;
  for (auto it = voxels_.begin(); it != voxels_.end();)
    it = (it->second.front().cast<double>() - position).squaredNorm() > r2 ? voxels_.erase(it) : std::next(it);
}

PointCloud LocalMap::points() const {
  // Sorted by key: the same map gives the same cloud, whatever the hash order.
  std::vector<Key> keys;
  keys.reserve(voxels_.size());
  for (const auto& kv : voxels_) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  PointCloud out;
  out.reserve(size());
  for (Key k : keys)
    for (const auto& p : voxels_.at(k)) out.push_back(p);
  return out;
}

std::size_t LocalMap::size() const {
  std::size_t n = 0;
  for (const auto& kv : voxels_) n += kv.second.size();
  return n;
}

PointCloud voxelDownsample(const PointCloud& cloud, double size) {
  if (!(size > 0)) throw std::invalid_argument("fpps: voxel size must be > 0");
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(cloud.size());
  PointCloud out;
  const double inv = 1.0 / size;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (cloud.isFinite(i) && seen.insert(packVoxel(cloud.point(i), inv)).second) out.push_back(cloud.point(i));
  return out;
}

}  // namespace fpps
