#include "fpps/local_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "map/voxel_index.h"

namespace fpps {

namespace {
// std::floor without a libm call (x86-64's baseline has no roundsd); the
// same value for |v| < 2^62, clamped below anyway.
std::int64_t floorToInt(double v) {
  const double c = std::clamp(v, -4e18, 4e18);
  const auto i = static_cast<std::int64_t>(c);  // towards zero
  return i - (double(i) > c ? 1 : 0);
}

// Voxel coordinates packed in 21 bits each (offset by 2^20): +-1e6 voxels.
std::uint64_t packVoxel(const Eigen::Vector3f& p, double inv) {
  std::uint64_t k = 0;
  for (int a = 0; a < 3; ++a) {
    const auto c = floorToInt(double(p(a)) * inv) + (std::int64_t(1) << 20);
    k = (k << 21) | (std::uint64_t(std::clamp<std::int64_t>(c, 0, (1 << 21) - 1)));
  }
  return k;
}
}  // namespace

LocalMap::LocalMap(const LocalMapOptions& o) : o_(o), index_(std::make_unique<VoxelIndex>()) {
  if (!(o.voxel_size > 0) || !(o.radius > 0) || o.points_per_voxel == 0)
    throw std::invalid_argument("fpps: local map needs voxel size > 0, radius > 0 and points per voxel >= 1");
}

LocalMap::~LocalMap() = default;
LocalMap::LocalMap(LocalMap&&) noexcept = default;
LocalMap& LocalMap::operator=(LocalMap&&) noexcept = default;

LocalMap::Key LocalMap::key(const Eigen::Vector3f& p) const {
  return packVoxel(p, 1.0 / o_.voxel_size);
}

void LocalMap::clear() {
  index_->clear(), keys_.clear(), count_.clear(), xyz_.clear();
}

void LocalMap::update(const PointCloud& world, const Eigen::Vector3d& position) {
  const std::size_t n = o_.points_per_voxel;
  for (std::size_t i = 0; i < world.size(); ++i) {
    if (!world.isFinite(i)) continue;
    const float* p = world.data() + 4 * i;
    const Key k = key(world.point(i));
    const auto [slot, added] = index_->insert(k, std::uint32_t(keys_.size()));
    if (added) {
      keys_.push_back(k);
      count_.push_back(0);
      xyz_.resize(xyz_.size() + 3 * n);
    }
    const std::uint32_t v = *slot;
    if (count_[v] == n) continue;
    std::copy(p, p + 3, xyz_.begin() + long(3 * (n * v + count_[v])));
    ++count_[v];
  }
  const double r2 = o_.radius * o_.radius;
  for (std::size_t v = keys_.size(); v-- > 0;) {
    const Eigen::Map<const Eigen::Vector3f> first(xyz_.data() + 3 * n * v);
    if ((first.cast<double>() - position).squaredNorm() > r2) eraseVoxel(v);
  }
}

// Swaps the last voxel into v's place.
void LocalMap::eraseVoxel(std::size_t v) {
  const std::size_t n = o_.points_per_voxel, last = keys_.size() - 1;
  index_->erase(keys_[v]);
  if (v != last) {
    keys_[v] = keys_[last];
    count_[v] = count_[last];
    std::copy(xyz_.begin() + long(3 * n * last), xyz_.begin() + long(3 * n * (last + 1)),
              xyz_.begin() + long(3 * n * v));
    *index_->find(keys_[v]) = std::uint32_t(v);
  }
  keys_.pop_back(), count_.pop_back(), xyz_.resize(3 * n * last);
}

PointCloud LocalMap::points() const {
  PointCloud out;
  points(out);
  return out;
}

void LocalMap::points(PointCloud& out) const {
  const std::size_t n = o_.points_per_voxel;
  out.resize(size());
  float* o = out.data();
  for (std::size_t v = 0; v < keys_.size(); ++v)
    for (std::size_t j = 0; j < count_[v]; ++j, o += 4)
      std::memcpy(o, xyz_.data() + 3 * (n * v + j), 3 * sizeof(float));
}

std::size_t LocalMap::size() const {
  std::size_t total = 0;
  for (std::uint32_t c : count_) total += c;
  return total;
}

PointCloud voxelDownsample(const PointCloud& cloud, double size) {
  if (!(size > 0)) throw std::invalid_argument("fpps: voxel size must be > 0");
  thread_local VoxelIndex seen;  // its memory, from scan to scan
  seen.clearFor(cloud.size() / 4);
  PointCloud out;
  out.reserve(cloud.size() / 4);
  const double inv = 1.0 / size;
  VoxelIndex::Key last = VoxelIndex::kEmpty;  // a scan's next point often shares its voxel: no lookup then
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.isFinite(i)) continue;
    const VoxelIndex::Key key = packVoxel(cloud.point(i), inv);
    if (key != last && seen.insert(key, 0).second) out.push_back(cloud.point(i));
    last = key;
  }
  return out;
}

}  // namespace fpps
