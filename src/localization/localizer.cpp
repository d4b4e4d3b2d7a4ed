#include "fpps/localizer.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "fpps/local_map.h"
#include "fpps/sampling.h"

namespace fpps {

Localizer::Localizer(IterativeClosestPoint& icp, std::shared_ptr<const PointCloud> map, const Pose& initial,
                     const LocalizerOptions& options)
    : icp_(icp), map_(std::move(map)), o_(options), last_good_(initial) {
  if (!map_ || map_->empty()) throw std::invalid_argument("fpps: localizer: the map is empty");
  checkOptions();
  icp_.setInputTarget(map_);  // prepared at the first align, kept for every frame after
}

Localizer::Localizer(IterativeClosestPoint& icp, std::shared_ptr<const TileSource> tiles, const Pose& initial,
                     const LocalizerOptions& options)
    : icp_(icp), o_(options), last_good_(initial) {
  checkOptions();
  if (!(o_.tile_range > 0)) throw std::invalid_argument("fpps: localizer: tile_range must be positive");
  if (!(o_.lookahead_frames >= 0)) throw std::invalid_argument("fpps: localizer: lookahead_frames must be >= 0");
  tiles_ = std::make_unique<TileCache>(std::move(tiles), o_.tile_range);
}

void Localizer::checkOptions() const {
  if (!(o_.min_inlier_share > 0 && o_.min_inlier_share <= 1))
    throw std::invalid_argument("fpps: localizer: min_inlier_share must be in (0, 1]");
}

// The tiles about the prediction and ahead of it along the last motion; a
// changed set becomes the new target (prepared at the next align). Returns
// the milliseconds it took.
double Localizer::loadTiles(const Pose& prediction) {
  const auto start = std::chrono::steady_clock::now();
  const Eigen::Vector2d at = prediction.topRightCorner<2, 1>(), from = last_good_.topRightCorner<2, 1>();
  if (tiles_->update(at, at + o_.lookahead_frames * (at - from))) icp_.setInputTarget(tiles_->points());
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The covariance of the ICP's last pose (the one that landed), its
// perturbation moved from the target's frame to the map's: v_map = v + c x w.
EstimateCovariance Localizer::mapCovariance() {
  EstimateCovariance c = icp_.getCovariance();
  if (!tiles_ || !c.valid || !c.matrix.allFinite()) return c;
  const Eigen::Vector3d o = tiles_->origin();
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Identity();
  A.bottomLeftCorner<3, 3>() << 0, -o.z(), o.y(), o.z(), 0, -o.x(), -o.y(), o.x(), 0;  // [o]x
  c.matrix = A * c.matrix * A.transpose();
  return c;
}

Localizer::Attempt Localizer::attempt(const Pose& from, std::size_t source_points) {
  if (tiles_ && tiles_->points()->empty()) return {from, 0, INFINITY, false};  // no map about the prediction
  // The target's frame: the map's, or the resident tiles' (moved by -origin).
  Pose into_target = Pose::Identity();
  if (tiles_) into_target.topRightCorner<3, 1>() = -tiles_->origin();
  icp_.setTransformationMatrix((into_target * from).cast<float>());
  const Pose pose = into_target.inverse() * icp_.align().cast<double>();
  const StopReason why = icp_.getStopReason();
  if (why == StopReason::NotEnoughCorrespondences || why == StopReason::Degenerate) return {from, 0, INFINITY, false};
  // One pass gives both: the share of points within the max distance, and their RMSE.
  const Correspondences near = icp_.getCorrespondences();
  double sum = 0;
  for (const Correspondence& c : near) sum += c.squared_distance;
  const double rmse = near.empty() ? INFINITY : std::sqrt(sum / double(near.size()));
  return {pose, double(near.size()) / double(source_points), rmse, icp_.hasConverged()};
}

bool Localizer::lands(const Attempt& a) const {
  return a.converged && a.inlier_share >= o_.min_inlier_share && a.rmse <= o_.max_rmse;
}

namespace {
// The points within `range` of the sensor.
PointCloud withinRange(const PointCloud& scan, double range) {
  PointCloud out;
  out.reserve(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (scan.point(i).squaredNorm() <= range * range) out.push_back(scan.point(i));
  return out;
}

// Seeds about `centre`: every offset in x and y and in yaw, the sensor's own axes.
std::vector<Pose> searchSeeds(const Pose& centre, const LocalizerOptions& o) {
  std::vector<Pose> seeds;
  for (double dx : o.search_offsets_m)
    for (double dy : o.search_offsets_m)
      for (double yaw : o.search_yaw_deg) {
        Pose step = Pose::Identity();
        step.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        step.topRightCorner<3, 1>() = Eigen::Vector3d(dx, dy, 0);
        seeds.push_back(centre * step);
      }
  return seeds;
}
}  // namespace

// Every seed briefly (a few iterations each), then the best refined with the
// full iteration count.
Localizer::Attempt Localizer::search(const Pose& centre, std::size_t source_points) {
  const int iterations = icp_.getMaximumIterations();
  icp_.setMaximumIterations(o_.search_iterations);
  Attempt best{centre, -1, INFINITY, false};
  auto better = [&](const Attempt& a) {  // near enough of the map, then the closest fit
    const bool near = a.inlier_share >= o_.min_inlier_share, best_near = best.inlier_share >= o_.min_inlier_share;
    return near != best_near ? near : near ? a.rmse < best.rmse : a.inlier_share > best.inlier_share;
  };
  for (const Pose& seed : searchSeeds(centre, o_)) {
    const Attempt a = attempt(seed, source_points);
    if (better(a)) best = a;
  }
  icp_.setMaximumIterations(iterations);
  return attempt(best.pose, source_points);
}

LocalizedFrame Localizer::localize(const PointCloud& scan, const std::optional<Pose>& prior) {
  const auto start = std::chrono::steady_clock::now();
  PointCloud returns = sensorReturns(scan);
  if (tiles_) returns = withinRange(returns, o_.tile_range);
  const PointCloud spread = o_.source_voxel > 0 ? voxelDownsample(returns, o_.source_voxel) : returns;
  PointCloud source = o_.sample ? randomSample(spread, o_.sample, frames_.size()) : spread;
  const std::size_t n = source.size();
  if (n < 3) throw std::invalid_argument("fpps: localizer: the scan has fewer than 3 points");
  icp_.setInputSource(std::move(source));
  // Predict: the last good pose moved by the prior or the last motion (none after a lost frame).
  const Pose motion = prior ? *prior : (o_.constant_velocity && !lost_ ? velocity_ : Pose(Pose::Identity()));
  const Pose prediction = last_good_ * motion;
  const double tiles_ms = tiles_ ? loadTiles(prediction) : 0;
  Attempt best = attempt(prediction, n);
  bool recovered = false;
  if (!lands(best)) best = search(prediction, n), recovered = lands(best);
  LocalizedFrame f;
  f.frame = frames_.size();
  f.lost = !lands(best);
  f.recovered = recovered;
  f.pose = f.lost ? prediction : best.pose;
  f.inlier_share = best.inlier_share;
  f.rmse = best.rmse;
  f.fitness = best.rmse * best.rmse;
  f.iterations = icp_.getIterations();
  f.conditioning = icp_.getConditioning();
  if (!f.lost) f.covariance = mapCovariance();
  f.map_points = mapPoints();
  f.tiles_ms = tiles_ms;
  if (!f.lost) {
    velocity_ = lost_ || frames_.empty() ? Pose(Pose::Identity()) : Pose(last_good_.inverse() * best.pose);
    last_good_ = best.pose;
  }
  lost_ = f.lost;
  f.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  frames_.push_back(f);
  return f;
}

PointCloud buildMap(const Sequence& sequence, const Trajectory& velodyne_poses, const std::vector<std::size_t>& frames,
                    double voxel) {
  if (frames.empty()) throw std::invalid_argument("fpps: map: no frames to build it from");
  PointCloud merged;
  for (std::size_t i : frames) {
    if (i >= velodyne_poses.size())
      throw std::invalid_argument("fpps: map: no pose for frame " + std::to_string(i) + " (" +
                                  std::to_string(velodyne_poses.size()) + " poses)");
    const PointCloud scan = transformed(sensorReturns(sequence.readScan(i).points), velodyne_poses[i].cast<float>());
    for (std::size_t k = 0; k < scan.size(); ++k) merged.push_back(scan.point(k));
    if (voxel > 0 && merged.size() > 8'000'000) merged = voxelDownsample(merged, voxel);  // bounded while merging
  }
  return voxel > 0 ? voxelDownsample(merged, voxel) : merged;
}

}  // namespace fpps
