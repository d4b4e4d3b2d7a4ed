// Tiled maps: a tile directory read back as written (malformed ones named),
// the resident tiles along a 20 km street (loaded ahead, dropped behind,
// bounded whatever the street's length, no reload on a boundary), and
// scans localized along it with only those tiles prepared.
#include "fpps/map_tiles.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "fpps/io.h"
#include "fpps/localizer.h"
#include "fpps/tile_cache.h"
#include "test_data.h"

namespace fpps {
namespace {

// A street along x, 20 m wide, drawn tile by tile on demand (never whole):
// the ground, on each side the facades of buildings set back by different
// depths, and poles, all drawn from the tile's key. Points every 0.4 m.
class Street : public TileSource {
 public:
  static constexpr double kTile = 50, kLength = 20000, kSpacing = 0.4;
  double tileSize() const override { return kTile; }
  bool has(const TileKey& k) const override {
    return k.first >= 0 && k.first * kTile < kLength && k.second >= -1 && k.second < 1;
  }
  PointCloud load(const TileKey& k) const override {
    PointCloud tile = draw(k);
    ++loads, points_loaded += tile.size();
    return tile;
  }
  mutable std::size_t loads = 0, points_loaded = 0;

 private:
  PointCloud draw(const TileKey& k) const {
    PointCloud tile;
    const double x0 = k.first * kTile, y0 = k.second * kTile;
    auto inside = [&](double x, double y) { return x >= x0 && x < x0 + kTile && y >= y0 && y < y0 + kTile; };
    for (double x = x0; x < x0 + kTile; x += kSpacing)
      for (double y = -10; y <= 10; y += kSpacing)
        if (inside(x, y)) tile.push_back(float(x), float(y), -1.7f);
    std::mt19937 draw(unsigned(k.first * 7919 + 13));
    std::uniform_real_distribution<double> length(6, 15), depth(0, 3), along(x0, x0 + kTile), across(-8, 8);
    for (double side : {-1.0, 1.0}) {  // facades of buildings 6-15 m long, each set back 0-3 m
      double previous_y = 10;
      for (double start = x0; start < x0 + kTile;) {
        const double end = std::min(start + length(draw), x0 + kTile), y = 10 + depth(draw);
        for (double z = -1.7; z < 6; z += kSpacing) {
          for (double x = start; x < end; x += kSpacing)
            if (inside(x, side * y)) tile.push_back(float(x), float(side * y), float(z));
          for (double w = std::min(y, previous_y); w < std::max(y, previous_y); w += kSpacing)  // the step between
            if (inside(start, side * w)) tile.push_back(float(start), float(side * w), float(z));
        }
        previous_y = y, start = end;
      }
    }
    for (int p = 0; p < 6; ++p) {  // poles, 0.3 m round, 5 m tall
      const double px = along(draw), py = across(draw);
      for (double a = 0; a < 2 * M_PI; a += 0.25)
        for (double z = -1.7; z < 3.3; z += kSpacing) {
          const double x = px + 0.3 * std::cos(a), y = py + 0.3 * std::sin(a);
          if (inside(x, y)) tile.push_back(float(x), float(y), float(z));
        }
    }
    return tile;
  }
};

Pose at(double x, double yaw_deg = 0) {
  Pose p = Pose::Identity();
  p.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p(0, 3) = x;
  return p;
}

// What a sensor at `pose` sees of the street: its points within 60 m, in the
// sensor's frame, with 1 cm of noise.
PointCloud scanAt(const Street& street, const Pose& pose) {
  std::mt19937 draw(unsigned(pose(0, 3)));
  std::normal_distribution<float> noise(0, 0.01f);
  const Eigen::Matrix4f to_sensor = pose.inverse().cast<float>();
  PointCloud scan;
  const TileKey lo = tileOf(pose(0, 3) - 60, -60, Street::kTile), hi = tileOf(pose(0, 3) + 60, 60, Street::kTile);
  for (long ix = lo.first; ix <= hi.first; ++ix)
    for (long iy = lo.second; iy <= hi.second; ++iy) {
      if (!street.has({ix, iy})) continue;
      const PointCloud tile = street.load({ix, iy});
      for (std::size_t i = 0; i < tile.size(); ++i) {
        const Eigen::Vector3f p = (to_sensor * tile.point(i).homogeneous()).head<3>();
        if (p.norm() < 60) scan.push_back(p + Eigen::Vector3f(noise(draw), noise(draw), noise(draw)));
      }
    }
  street.loads = street.points_loaded = 0;  // the sensor's own reads are not the cache's
  return scan;
}

TEST(MapTiles, ADirectoryReadsBackAsWrittenAndBadOnesAreNamed) {
  PointCloud map;
  std::mt19937 draw(5);
  std::uniform_real_distribution<float> u(-120, 120);
  for (int i = 0; i < 20000; ++i) map.push_back(u(draw), u(draw), u(draw) / 10);
  const std::string dir = ::testing::TempDir() + "fpps_tiles_" + std::to_string(::getpid());
  const std::size_t written = writeMapTiles(dir, map, 50);
  const auto expected = cutIntoTiles(map, 50);
  EXPECT_EQ(written, expected.size());
  EXPECT_EQ(written, 36u);  // -150..150 in x and y: 6 x 6 tiles
  ASSERT_TRUE(isTileDirectory(dir));
  const TileDirectory tiles(dir);
  EXPECT_EQ(tiles.tileSize(), 50);
  EXPECT_EQ(tiles.points(), map.size());
  for (const auto& [key, points] : expected) {
    ASSERT_TRUE(tiles.has(key));
    const PointCloud read = tiles.load(key);
    ASSERT_EQ(read.size(), points.size());
    for (std::size_t i = 0; i < read.size(); ++i) EXPECT_EQ(read.point(i), points.point(i));
    for (std::size_t i = 0; i < read.size(); ++i) EXPECT_EQ(tileOf(read.point(i).x(), read.point(i).y(), 50), key);
  }
  EXPECT_FALSE(tiles.has({9, 9}));
  auto rewrite = [&](const std::string& text) { std::ofstream(dir + "/tiles.txt") << text; };
  auto fails = [&](const std::string& words, const TileKey& key) {
    try {
      TileDirectory{dir}.load(key);
      ADD_FAILURE() << "no error; expected: " << words;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  auto name = [](const TileKey& k) { return std::to_string(k.first) + " " + std::to_string(k.second); };
  const TileKey first = expected.begin()->first, second = std::next(expected.begin())->first;
  std::filesystem::remove(dir + "/" + std::to_string(first.first) + "_" + std::to_string(first.second) + ".bin");
  fails(std::to_string(first.first) + "_" + std::to_string(first.second) + ".bin", first);
  rewrite("fpps map tiles\ntile_size 50\n" + name(second) + " 5\n");
  fails("the index says 5", second);
  rewrite("fpps map tiles\ntile_size -5\n");
  fails("tile_size S", second);
  rewrite("a cloud\n");
  fails("not a tile index", second);
  rewrite("fpps map tiles\ntile_size 50\n1 x 3\n");
  fails("line 3 must be", second);
  rewrite("fpps map tiles\ntile_size 50\n");
  fails("lists no tiles", second);
  EXPECT_THROW(cutIntoTiles(map, 0), std::invalid_argument);
}

// 20 km in 10 m steps, then back and forth over one boundary: every tile is
// loaded once and before the vehicle is within range of it (ahead), dropped
// once behind, and the resident points never exceed a few tiles' worth.
TEST(MapTiles, TheResidentTilesFollowTheVehicleAlong20KmOfStreet) {
  auto street = std::make_shared<Street>();
  TileCache cache(street, 60);
  const double step = 10, lookahead = 3;  // frames ahead
  std::size_t max_points = 0, max_tiles = 0;
  for (double x = 0; x < Street::kLength; x += step) {
    cache.update({x, 0}, {x + lookahead * step, 0});
    max_points = std::max(max_points, cache.points()->size());
    max_tiles = std::max(max_tiles, cache.residentTiles());
    ASSERT_TRUE(cache.resident(tileOf(std::min(x + 90, Street::kLength - 1), 0, Street::kTile))) << x;  // ahead
    if (x > 200) ASSERT_FALSE(cache.resident(tileOf(x - 200, 0, Street::kTile))) << x;                  // behind
  }
  const std::size_t tiles_along = std::size_t(Street::kLength / Street::kTile) * 2;  // two rows: y < 0 and y >= 0
  std::cout << "[tiles] 20 km: " << cache.loads() << " loads, " << cache.drops() << " drops, resident at most "
            << max_tiles << " tiles, " << max_points << " points of the street's " << street->points_loaded << "\n";
  EXPECT_EQ(cache.loads(), tiles_along);
  EXPECT_EQ(street->loads, tiles_along);
  EXPECT_EQ(cache.drops() + cache.residentTiles(), cache.loads());
  EXPECT_LE(max_tiles, 12u);  // 2 rows of (range 60 + a tile's hysteresis behind, 60 + 30 ahead) / 50 m
  EXPECT_LT(max_points, street->points_loaded / 50);
  const std::size_t loads = cache.loads();
  for (int k = 0; k < 100; ++k) cache.update({1000 + (k % 2 ? 1 : -1), 0}, {1000, 0});  // dithering at 1 km
  const std::size_t after_jump = cache.loads() - loads;
  for (int k = 0; k < 100; ++k) cache.update({1000 + (k % 2 ? 1 : -1), 0}, {1000, 0});
  EXPECT_EQ(cache.loads() - loads, after_jump);  // the jump back loads once; dithering none
  EXPECT_THROW(TileCache(street, 0), std::invalid_argument);
  EXPECT_THROW(TileCache(nullptr, 60), std::invalid_argument);
}

// Scans every 500 m along the street, each from a prior 0.3 m and 1 degree
// off the true motion: every one lands within a centimetre, with only the
// tiles about it prepared; off the map's end it is lost, not placed.
TEST(MapTiles, ScansAlongTheStreetLandWithOnlyTheirTilesPrepared) {
  auto street = std::make_shared<Street>();
  IterativeClosestPoint icp = test::paperIcp("cpu", Method::PointToPlane);
  LocalizerOptions o;
  o.tile_range = 60;
  o.lookahead_frames = 0;
  Localizer localizer(icp, street, at(0.4, 1), o);
  std::size_t max_points = 0;
  Pose previous = at(0);
  for (double x = 0; x < Street::kLength; x += 500) {
    const Pose truth = at(x + 0.3 * std::sin(x), 0.5 * std::cos(x));
    const Pose error = at(0.3, 1);
    const LocalizedFrame f = localizer.localize(scanAt(*street, truth), (previous.inverse() * truth) * error);
    previous = truth;
    max_points = std::max(max_points, f.map_points);
    ASSERT_FALSE(f.lost) << "at " << x << " m: inliers " << f.inlier_share << ", RMSE " << f.rmse << " "
                         << toString(icp.getStopReason()) << " map " << f.map_points << " corr "
                         << icp.getCorrespondences().size();
    EXPECT_LT((f.pose.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm(), 0.01) << x;
  }
  std::cout << "[tiles] localized along 20 km: resident at most " << max_points << " points, "
            << localizer.tiles()->loads() << " tile loads\n";
  EXPECT_LT(max_points, 10 * 15000u);
  const LocalizedFrame beyond = localizer.localize(scanAt(*street, at(19900)), at(1000));  // to 20.5 km, past the end
  EXPECT_TRUE(beyond.lost);
}

}  // namespace
}  // namespace fpps
