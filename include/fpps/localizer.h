#pragma once
// Localization in a prior map: one fixed target (the map, prepared once:
// grid, normals, device upload), every scan registered against it from a
// prediction. A frame that did not land (too few of its points near the map)
// is reported lost, not written as a pose; the localizer then searches around
// the last good pose (seeds in translation and yaw) and says when it is found.
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "fpps/icp.h"
#include "fpps/point_cloud.h"
#include "fpps/sequence.h"
#include "fpps/tile_cache.h"

namespace fpps {

struct LocalizerOptions {
  std::size_t sample = kPaperSample;  // source points per scan, after a 1 m voxel grid spreads them
  double source_voxel = 1.0;          // m; 0: sample the scan as it is
  bool constant_velocity = true;
  // A frame lands when at least this share of its source points lies within
  // the max correspondence distance of the map at the solution, and their
  // RMSE is at most max_rmse. Measured against maps of 0.1 m voxels (the
  // raw drive's and a synthetic drive's even frames): landed frames
  // 0.995-1 and 0.11-0.19 m; poses 2-8 m and 15-30 degrees off 0.50-0.92
  // and 0.35-0.40 m (docs/localization.md).
  double min_inlier_share = 0.95;
  double max_rmse = 0.3;  // m
  // The search around the last good pose after a lost frame: offsets in x
  // and y (m) and in yaw (degrees), every combination tried.
  std::vector<double> search_offsets_m = {-4, -2, 0, 2, 4};
  std::vector<double> search_yaw_deg = {-30, -15, 0, 15, 30};
  int search_iterations = 8;  // per seed; the best seed is then refined with the full count
  // A tiled map: the tiles within this range (m) of the predicted pose, and
  // of the pose `lookahead_frames` further along the motion, are resident;
  // the scan's points beyond it are not used (the map there is not loaded).
  double tile_range = 100;
  double lookahead_frames = 10;
};

struct LocalizedFrame {
  std::size_t frame = 0;
  bool lost = false;             // did not land: `pose` is the prediction, not a measurement
  bool recovered = false;        // the prediction did not land; the search around it did
  Pose pose = Pose::Identity();  // map <- sensor
  double inlier_share = 0, rmse = 0, fitness = 0;
  int iterations = 0;
  double latency_ms = 0;
  std::size_t map_points = 0;     // the target's: the whole map, or the resident tiles'
  double tiles_ms = 0;            // loading and merging tiles (in latency_ms; the new target's preparation is in align)
  Conditioning conditioning;      // point-to-plane only
  EstimateCovariance covariance;  // of the pose, for a frame that landed (covariance.h)
};

class Localizer {
 public:
  // `icp` carries the backend and the ICP settings; it must outlive the
  // Localizer. The map is its target from here on (prepared once).
  // `initial`: the first scan's pose in the map (map <- sensor), a guess.
  Localizer(IterativeClosestPoint& icp, std::shared_ptr<const PointCloud> map, const Pose& initial,
            const LocalizerOptions& options = {});
  // `prior`, where given, is the motion since the previous scan (it maps
  // this scan's points into the previous scan's frame), in place of constant velocity.
  // A tiled map: only the tiles about the vehicle are read and prepared,
  // and dropped behind it (see TileCache); the first scan's tiles are
  // loaded around `initial`.
  Localizer(IterativeClosestPoint& icp, std::shared_ptr<const TileSource> tiles, const Pose& initial,
            const LocalizerOptions& options = {});
  LocalizedFrame localize(const PointCloud& scan, const std::optional<Pose>& prior = std::nullopt);
  const std::vector<LocalizedFrame>& frames() const { return frames_; }
  std::size_t mapPoints() const { return tiles_ ? tiles_->points()->size() : map_->size(); }
  const TileCache* tiles() const { return tiles_.get(); }  // null for a whole map

 private:
  struct Attempt {
    Pose pose;
    double inlier_share, rmse;
    bool converged;
  };
  Attempt attempt(const Pose& from, std::size_t source_points);
  bool lands(const Attempt& a) const;
  Attempt search(const Pose& centre, std::size_t source_points);
  void checkOptions() const;
  double loadTiles(const Pose& prediction);
  EstimateCovariance mapCovariance();
  IterativeClosestPoint& icp_;
  std::shared_ptr<const PointCloud> map_;
  std::unique_ptr<TileCache> tiles_;
  LocalizerOptions o_;
  Pose last_good_, velocity_ = Pose::Identity();
  bool lost_ = false;
  std::vector<LocalizedFrame> frames_;
};

// `fpps map`'s voxel (m): as accurate as 0.1 m on the raw drive, at half the
// time a frame, and on KITTI seq 07 the default localizer as accurate on it
// as plain point-to-plane on every return (docs/localization.md).
constexpr double kMapVoxel = 0.2;

// A map from scans placed by their poses (map <- Velodyne, one per frame of
// the sequence): `frames` merged, thinned to one point per voxel (m; 0: all).
PointCloud buildMap(const Sequence& sequence, const Trajectory& velodyne_poses, const std::vector<std::size_t>& frames,
                    double voxel);

}  // namespace fpps
