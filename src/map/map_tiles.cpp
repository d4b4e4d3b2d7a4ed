#include "fpps/map_tiles.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "fpps/io.h"
#include "io/text_lines.h"

namespace fpps {
namespace {
constexpr const char* kIndex = "tiles.txt";
constexpr const char* kMagic = "fpps map tiles";

std::string tileFile(const std::string& dir, const TileKey& k) {
  return dir + "/" + std::to_string(k.first) + "_" + std::to_string(k.second) + ".bin";
}

bool parseLong(const std::string& word, long& out) {
  double d = 0;
  if (!text::parseDouble(word, d) || d != std::floor(d) || std::fabs(d) > 1e15) return false;
  out = long(d);
  return true;
}
}  // namespace

TileKey tileOf(double x, double y, double tile_size) {
  return {long(std::floor(x / tile_size)), long(std::floor(y / tile_size))};
}

std::map<TileKey, PointCloud> cutIntoTiles(const PointCloud& map, double tile_size) {
  if (!(tile_size > 0)) throw std::invalid_argument("fpps: map tiles: the tile size must be positive");
  std::map<TileKey, PointCloud> tiles;
  for (std::size_t i = 0; i < map.size(); ++i) {
    if (!map.isFinite(i)) continue;
    const float* p = map.data() + 4 * i;
    tiles[tileOf(p[0], p[1], tile_size)].push_back(map.point(i));
  }
  return tiles;
}

std::size_t writeMapTiles(const std::string& dir, const PointCloud& map, double tile_size) {
  const std::map<TileKey, PointCloud> tiles = cutIntoTiles(map, tile_size);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError(dir + ": cannot create the tile directory (" + ec.message() + ")");
  std::ofstream index(dir + "/" + kIndex);
  index << kMagic << "\ntile_size " << tile_size << "\n";
  for (const auto& [key, points] : tiles) {
    writeCloud(tileFile(dir, key), points);
    index << key.first << " " << key.second << " " << points.size() << "\n";
  }
  if (!index) throw IoError(dir + "/" + kIndex + ": cannot write the tile index");
  return tiles.size();
}

bool isTileDirectory(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path + "/" + kIndex, ec);
}

TileDirectory::TileDirectory(std::string dir) : dir_(std::move(dir)) {
  const std::string name = dir_ + "/" + kIndex;
  const std::string bytes = readFileBytes(name, std::size_t(1) << 28);
  std::size_t pos = 0;
  std::string line;
  if (!text::nextLine(bytes, pos, line) || line != kMagic)
    throw IoError(name + ": not a tile index (its first line is not \"" + kMagic + "\")");
  const auto size_words = text::nextLine(bytes, pos, line) ? text::split(line) : std::vector<std::string>{};
  if (size_words.size() != 2 || size_words[0] != "tile_size" || !text::parseDouble(size_words[1], size_) ||
      !(size_ > 0))
    throw IoError(name + ": line 2 must be \"tile_size S\" with S > 0");
  for (std::size_t number = 3; text::nextLine(bytes, pos, line); ++number) {
    const auto w = text::split(line);
    if (w.empty()) continue;
    TileKey key;
    std::size_t points = 0;
    if (w.size() != 3 || !parseLong(w[0], key.first) || !parseLong(w[1], key.second) || !text::parseSize(w[2], points))
      throw IoError(name + ": line " + std::to_string(number) + " must be \"ix iy points\"");
    points_[key] = points;
  }
  if (points_.empty()) throw IoError(name + ": the index lists no tiles");
}

PointCloud TileDirectory::load(const TileKey& key) const {
  const auto it = points_.find(key);
  if (it == points_.end())
    throw std::out_of_range("fpps: map tiles: no tile " + std::to_string(key.first) + " " + std::to_string(key.second));
  PointCloud tile = readCloud(tileFile(dir_, key));
  if (tile.size() != it->second)
    throw IoError(tileFile(dir_, key) + ": " + std::to_string(tile.size()) + " points, the index says " +
                  std::to_string(it->second));
  return tile;
}

std::size_t TileDirectory::points() const {
  std::size_t n = 0;
  for (const auto& [key, count] : points_) n += count;
  return n;
}

}  // namespace fpps
