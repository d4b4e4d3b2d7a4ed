#include "fpps/local_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "cloud/host_clones.h"
#include "map/voxel_index.h"
#include "map/voxel_parts.h"

namespace fpps {

namespace {
// Voxel coordinates packed in 21 bits each (offset by 2^20): +-1e6 voxels.
// Branch-free (a block of keys without mispredictions): each coordinate is clamped
// before its floor to a range whose floor fits 32 bits (the same key as
// clamping after), and floored without a libm call (x86-64's baseline has no
// roundsd).
inline std::uint64_t voxelCoordinate(float x, double inv) {
  double c = double(x) * inv;
  c = c > -1048577.0 ? c : -1048577.0;  // NaN too: no conversion of one below
  c = c < 1048576.0 ? c : 1048576.0;
  const auto towards_zero = static_cast<std::int32_t>(c);
  std::int32_t v = towards_zero - (double(towards_zero) > c ? 1 : 0) + (1 << 20);
  v = v < 0 ? 0 : v;
  v = v > (1 << 21) - 1 ? (1 << 21) - 1 : v;
  return std::uint64_t(v);
}

inline std::uint64_t packVoxel(const float* p, double inv) {
  return voxelCoordinate(p[0], inv) << 42 | voxelCoordinate(p[1], inv) << 21 | voxelCoordinate(p[2], inv);
}

// The keys of n points (kEmpty for a non-finite one): the same IEEE
// operations in either clone, so the same keys.
FPPS_HOST_CLONES void voxelKeys(const float* xyzw, std::size_t n, double inv, std::uint64_t* keys) {
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = xyzw + 4 * i;
    const bool finite = std::isfinite(p[0]) & std::isfinite(p[1]) & std::isfinite(p[2]);
    keys[i] = packVoxel(p, inv) | (std::uint64_t(0) - std::uint64_t(!finite));  // kEmpty: all ones
  }
}
}  // namespace

LocalMap::LocalMap(const LocalMapOptions& o) : o_(o), index_(std::make_unique<VoxelIndex>()) {
  if (!(o.voxel_size > 0) || !(o.radius > 0) || o.points_per_voxel == 0)
    throw std::invalid_argument("fpps: local map needs voxel size > 0, radius > 0 and points per voxel >= 1");
}

LocalMap::~LocalMap() = default;
LocalMap::LocalMap(LocalMap&&) noexcept = default;
LocalMap& LocalMap::operator=(LocalMap&&) noexcept = default;

LocalMap::Key LocalMap::key(const float* p) const {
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
    const Key k = key(p);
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

namespace {
// The filter's table, its memory kept from scan to scan.
VoxelIndex& filterIndex(std::size_t points) {
  thread_local VoxelIndex seen;
  seen.clearFor(points / 4);
  return seen;
}

// Appends to `out` the first point of each voxel in [from, to) that `seen`
// does not hold yet (and its key to `keys`, where given).
void firstInVoxels(const PointCloud& cloud, std::size_t from, std::size_t to, double size, VoxelIndex& seen,
                   PointCloud& out, std::vector<std::uint64_t>* keys) {
  if (!(size > 0)) throw std::invalid_argument("fpps: voxel size must be > 0");
  const double inv = 1.0 / size;
  VoxelIndex::Key last = VoxelIndex::kEmpty;  // a scan's next point often shares its voxel: no lookup then
  constexpr std::size_t kBlock = 256;
  VoxelIndex::Key block[kBlock];
  for (std::size_t begin = from; begin < to; begin += kBlock) {
    const std::size_t n = std::min(kBlock, to - begin);
    voxelKeys(cloud.data() + 4 * begin, n, inv, block);
    for (std::size_t j = 0; j < n; ++j) {
      if (block[j] == VoxelIndex::kEmpty) continue;
      if (block[j] != last && seen.insert(block[j], 0).second) {
        out.push_back(cloud.point(begin + j));
        if (keys) keys->push_back(block[j]);
      }
      last = block[j];
    }
  }
}
}  // namespace

PointCloud voxelDownsample(const PointCloud& cloud, double size) {
  PointCloud out;
  out.reserve(cloud.size() / 4);
  firstInVoxels(cloud, 0, cloud.size(), size, filterIndex(cloud.size()), out, nullptr);
  return out;
}

void filterPart(const PointCloud& cloud, std::size_t from, std::size_t to, double size, VoxelPart& part) {
  part.points.resize(0);
  part.points.reserve((to - from) / 4);
  part.keys.clear();
  part.seen.clearFor((to - from) / 4);
  firstInVoxels(cloud, from, to, size, part.seen, part.points, &part.keys);
}

PointCloud joinVoxelParts(std::vector<VoxelPart>& parts) {
  if (parts.empty()) return PointCloud();
  PointCloud out = std::move(parts[0].points);
  for (std::size_t p = 1; p < parts.size(); ++p)
    for (std::size_t j = 0; j < parts[p].keys.size(); ++j) {
      bool earlier = false;
      for (std::size_t q = 0; q < p && !earlier; ++q) earlier = parts[q].seen.find(parts[p].keys[j]) != nullptr;
      if (!earlier) out.push_back(parts[p].points.point(j));
    }
  return out;
}

}  // namespace fpps
