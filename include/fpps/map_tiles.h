#pragma once
// A map cut into square tiles on the ground plane (x, y), read one tile at a
// time: a city's map need not be held, only the tiles around the vehicle
// (fpps::TileCache keeps those). A tile directory, as `fpps map --tile-size`
// writes it, holds tiles.txt (the tile size, then one "ix iy points" line a
// tile) and one KITTI .bin file a tile, ix_iy.bin; tile (ix, iy) covers
// [ix s, (ix + 1) s) x [iy s, (iy + 1) s).
#include <cstddef>
#include <map>
#include <string>
#include <utility>

#include "fpps/point_cloud.h"

namespace fpps {

using TileKey = std::pair<long, long>;  // (ix, iy)

// Where a tiled map's tiles come from.
class TileSource {
 public:
  virtual ~TileSource() = default;
  virtual double tileSize() const = 0;  // m
  virtual bool has(const TileKey& key) const = 0;
  virtual PointCloud load(const TileKey& key) const = 0;  // the tile's points, in the map's frame
};

// The tile of a position on the ground plane.
TileKey tileOf(double x, double y, double tile_size);

// A map cut into tiles, each point in the tile under it.
std::map<TileKey, PointCloud> cutIntoTiles(const PointCloud& map, double tile_size);

// Writes `map` as a tile directory (created if missing); returns the number of tiles.
std::size_t writeMapTiles(const std::string& dir, const PointCloud& map, double tile_size);
// Whether `path` is a tile directory (holds tiles.txt).
bool isTileDirectory(const std::string& path);

// A tile directory, its index read once; a tile's points read when asked.
// IoError naming the file for a missing or malformed index or tile.
class TileDirectory : public TileSource {
 public:
  explicit TileDirectory(std::string dir);
  double tileSize() const override { return size_; }
  bool has(const TileKey& key) const override { return points_.count(key) != 0; }
  PointCloud load(const TileKey& key) const override;
  std::size_t tiles() const { return points_.size(); }
  std::size_t points() const;  // over every tile, as the index says

 private:
  std::string dir_;
  double size_ = 0;
  std::map<TileKey, std::size_t> points_;
};

// A map held whole, handed out by tiles (tests, and a map that fits).
class TiledCloud : public TileSource {
 public:
  TiledCloud(const PointCloud& map, double tile_size) : size_(tile_size), tiles_(cutIntoTiles(map, tile_size)) {}
  double tileSize() const override { return size_; }
  bool has(const TileKey& key) const override { return tiles_.count(key) != 0; }
  PointCloud load(const TileKey& key) const override { return tiles_.at(key); }

 private:
  double size_;
  std::map<TileKey, PointCloud> tiles_;
};

}  // namespace fpps
