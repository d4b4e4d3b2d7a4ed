#pragma once
// The tiles of a map around the vehicle, resident; the rest on disk (or
// wherever the TileSource has them). Every tile within `range` of the
// vehicle or of where it is expected next (ahead along its motion) is
// loaded; a tile is dropped once it lies over a tile size beyond that, so a
// vehicle that dithers on a tile boundary does not load and drop it in turn.
// Resident memory depends on the range and the tile size, not on the map's extent.
#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <memory>

#include "fpps/map_tiles.h"

namespace fpps {

class TileCache {
 public:
  // std::invalid_argument for no source, a tile size or range that is not positive.
  TileCache(std::shared_ptr<const TileSource> source, double range);
  // Loads and drops tiles for a vehicle at `at` expected at `ahead` (ground
  // plane, the map's frame); true when the resident tiles changed.
  bool update(const Eigen::Vector2d& at, const Eigen::Vector2d& ahead);
  // The resident tiles' points as one cloud (rebuilt by update when they
  // change), moved by -origin(): the corner of the tile under the vehicle at
  // that update. Coordinates about the vehicle keep float's resolution and
  // keep a point-to-plane system, linearised about the cloud's origin, well
  // conditioned 20 km from the map's.
  const std::shared_ptr<const PointCloud>& points() const { return merged_; }
  const Eigen::Vector3d& origin() const { return origin_; }
  std::size_t residentTiles() const { return resident_.size(); }
  std::size_t loads() const { return loads_; }
  std::size_t drops() const { return drops_; }
  bool resident(const TileKey& key) const { return resident_.count(key) != 0; }
  double range() const { return range_; }

 private:
  std::shared_ptr<const TileSource> source_;
  double range_;
  std::map<TileKey, PointCloud> resident_;
  std::shared_ptr<const PointCloud> merged_ = std::make_shared<const PointCloud>();
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::size_t loads_ = 0, drops_ = 0;
};

}  // namespace fpps
