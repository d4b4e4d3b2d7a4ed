#include "fpps/tile_cache.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fpps {
namespace {
// Distance on the ground plane from p to the square of tile `key`.
double distanceToTile(const Eigen::Vector2d& p, const TileKey& key, double s) {
  const double dx = std::max({0.0, key.first * s - p.x(), p.x() - (key.first + 1) * s});
  const double dy = std::max({0.0, key.second * s - p.y(), p.y() - (key.second + 1) * s});
  return std::hypot(dx, dy);
}
}  // namespace

TileCache::TileCache(std::shared_ptr<const TileSource> source, double range)
    : source_(std::move(source)), range_(range) {
  if (!source_) throw std::invalid_argument("fpps: tile cache: no tile source");
  if (!(source_->tileSize() > 0)) throw std::invalid_argument("fpps: tile cache: the tile size must be positive");
  if (!(range_ > 0)) throw std::invalid_argument("fpps: tile cache: the range must be positive");
}

bool TileCache::update(const Eigen::Vector2d& at, const Eigen::Vector2d& ahead) {
  const double s = source_->tileSize();
  auto nearest = [&](const TileKey& k) { return std::min(distanceToTile(at, k, s), distanceToTile(ahead, k, s)); };
  bool changed = false;
  for (auto it = resident_.begin(); it != resident_.end();) {
    if (nearest(it->first) > range_ + s) {
      it = resident_.erase(it), ++drops_, changed = true;
    } else {
      ++it;
    }
  }
  for (const Eigen::Vector2d& c : {at, ahead}) {
    const TileKey lo = tileOf(c.x() - range_, c.y() - range_, s), hi = tileOf(c.x() + range_, c.y() + range_, s);
    for (long ix = lo.first; ix <= hi.first; ++ix)
      for (long iy = lo.second; iy <= hi.second; ++iy) {
        const TileKey k{ix, iy};
        if (resident_.count(k) || distanceToTile(c, k, s) > range_ || !source_->has(k)) continue;
        resident_.emplace(k, source_->load(k));
        ++loads_, changed = true;
      }
  }
  if (changed) {
    const TileKey under = tileOf(at.x(), at.y(), s);
    origin_ = Eigen::Vector3d(double(under.first) * s, double(under.second) * s, 0);
    const Eigen::Vector3f o = origin_.cast<float>();
    auto merged = std::make_shared<PointCloud>();
    std::size_t n = 0;
    for (const auto& [key, tile] : resident_) n += tile.size();
    merged->reserve(n);
    for (const auto& [key, tile] : resident_)
      for (std::size_t i = 0; i < tile.size(); ++i) merged->push_back(tile.point(i) - o);
    merged_ = std::move(merged);
  }
  return changed;
}

}  // namespace fpps
