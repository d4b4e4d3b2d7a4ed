#include "fpps/odometry.h"

#include <Eigen/LU>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "cloud/both_at_once.h"
#include "fpps/deskew.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/scan_range.h"
#include "map/voxel_parts.h"

namespace fpps {

namespace {
double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// Whether a and b move a point at range `lever` apart by at most `length`
// (the translation plus the rotation's arc there).
bool sameWithin(const Pose& a, const Pose& b, double length, double lever) {
  const Pose d = a.inverse() * b;
  const double cosine = std::clamp(0.5 * (d.topLeftCorner<3, 3>().trace() - 1), -1.0, 1.0);
  return d.topRightCorner<3, 1>().norm() + std::acos(cosine) * std::max(lever, 0.0) <= length;
}

}  // namespace

Odometry::Odometry(IterativeClosestPoint& icp, const OdometryOptions& o)
    : icp_(icp),
      o_(o),
      map_(o.local_map),
      threshold_(o.initial_sigma, o.min_motion, o.max_range),
      prediction_error_(o.initial_sigma, o.min_motion, o.max_range, kPredictionWindow),
      fixed_distance_(icp.getMaxCorrespondenceDistance()) {
  if (!(o.map_voxel > 0)) throw std::invalid_argument("fpps: odometry map voxel must be > 0");
}

Pose Odometry::registerFrame(const PointCloud& raw, const std::vector<float>& times, const std::optional<Pose>& prior,
                             std::optional<double> stamp) {
  if (!times.empty() && times.size() != raw.size())
    throw std::invalid_argument("fpps: odometry: " + std::to_string(times.size()) + " capture times for a scan of " +
                                std::to_string(raw.size()) + " points");
  const auto start = std::chrono::steady_clock::now();
  const std::size_t index = o_.first + poses_.size();
  // Predict: x_pred = x_{t-1} * velocity (constant velocity), or the prior's motion ...
  const Pose& last = poses_.empty() ? Pose::Identity() : poses_.back();
  if (prior && !prior->allFinite()) throw std::invalid_argument("fpps: odometry: the motion prior is not finite");
  if (stamp && !std::isfinite(*stamp)) throw std::invalid_argument("fpps: odometry: the scan's stamp is not finite");
  const Pose guess = prior ? *prior : o_.constant_velocity ? predictedMotion(stamp) : Pose::Identity();
  if (stamp) last_gap_ = last_stamp_ ? std::optional<double>(*stamp - *last_stamp_) : std::nullopt;
  last_stamp_ = stamp;
  // ... deskew with the predicted motion over the scan (its finite points:
  // the scan itself when all are).
  const bool local = o_.map == MapMode::Local;
  PointCloud finite_points, deskewed, thinned;  // thinned: the scan in map voxels, its share of the map
  std::vector<std::size_t> kept;
  const PointCloud& finite = hasMissingReturns(raw) ? (finite_points = sensorReturns(raw, &kept)) : raw;
  const PointCloud& scan = o_.deskew ? (deskewed = deskew(finite, captureTimes(finite, times, kept), guess)) : finite;
  if (poses_.empty()) {  // the first scan: the world's origin and the first target
    if (local) thinned = voxelDownsample(scan, o_.map_voxel);
    poses_.push_back(Pose::Identity());
    keepAsTarget(scan, std::move(thinned), Pose::Identity());
    return poses_.back();
  }
  const double distance = o_.adaptive_threshold ? 3.0 * threshold_.sigma() : fixed_distance_;
  const std::optional<double> coarse = coarseDistance(distance);
  // Independent preparations, one per core: the source (a voxel grid first
  // spreads it evenly, as far points constrain rotation; then the sample);
  // the target (the map's points, in world coordinates, and their search
  // grid). The scan's share of the map, a second pass over a dense scan's
  // points, in two halves, each to the side free first.
  double map_ms = 0;
  PointCloud source;
  thread_local std::vector<VoxelPart> kept_halves(2);  // their memory, from scan to scan
  std::vector<VoxelPart>& halves = kept_halves;        // (by name a worker would see its own)
  std::atomic<std::size_t> next_half{local ? 0u : 2u};
  auto thinHalves = [&] {
    for (std::size_t h; (h = next_half++) < 2;)
      filterPart(scan, h * scan.size() / 2, (h + 1) * scan.size() / 2, o_.map_voxel, halves[h]);
  };
  bothAtOnce(
      [&] {
        const double voxel = o_.source_voxel >= 0 ? o_.source_voxel : (local ? 1.0 : 0.0);
        const PointCloud spread = voxel > 0 ? voxelDownsample(scan, voxel) : scan;
        source = o_.sample ? randomSample(spread, o_.sample, index) : spread;
        thinHalves();
      },
      [&] {
        if (!local) return;
        const auto t = std::chrono::steady_clock::now();
        applyPendingUpdate();  // the last scan's share of the map
        // Into the buffer the ICP no longer holds (no fresh pages), shared with it.
        std::swap(target_, spare_target_);
        if (!target_ || target_.use_count() > 1) target_ = std::make_shared<PointCloud>();
        map_.points(*target_);
        for (std::size_t i = 0; o_.with_last_scan && i < last_scan_world_.size(); ++i)
          target_->push_back(last_scan_world_.point(i));
        icp_.setInputTarget(std::shared_ptr<const PointCloud>(target_));
        if (!coarse) icp_.prepareTargetGrid(distance);
        map_ms += msSince(t);
        thinHalves();
      });
  if (local) thinned = joinVoxelParts(halves);
  if (local && coarse) {  // the coarse and fine stages' grids, one a thread
    const auto t = std::chrono::steady_clock::now();
    icp_.prepareTargetGrids(*coarse, distance);
    map_ms += msSince(t);
  }
  source_points_ = source.size();
  source_ = std::make_shared<const PointCloud>(std::move(source));
  icp_.setInputSource(source_);
  // Register: against the map in world coordinates, or the previous scan;
  // failing every route, the frame is posed by the prediction.
  const Pose prediction = local ? Pose(last * guess) : guess;
  StopReason why = StopReason::NotStarted;
  aligns_ = 0;
  const double median_range = o_.max_range > 0 ? o_.max_range : rangeQuantile(scan, 0.5);
  const std::optional<Pose> aligned =
      bestRoute(prediction, local ? last : Pose(Pose::Identity()), distance, coarse, median_range, why);
  const bool ok = aligned.has_value();
  const Pose registered = ok ? *aligned : prediction;
  map_ms += local ? icp_.getLastPreparationMs() : 0;  // the map's grid build
  const Pose pose = local ? registered : Pose(last * registered);
  const Pose motion = local ? Pose(last.inverse() * pose) : registered;
  // What the prediction missed by: for KISS-ICP's adaptive threshold (where asked for) over every
  // frame, its rotation at the scan's 95th percentile range; for the coarse stage over the latest
  // frames, at the median range (where most points are), and of the first motion, predicted by no
  // velocity, only the turn: a vehicle's speed is no error of a model it had no chance to use, a
  // sensor swung by hand is.
  if (ok) {
    Pose deviation = (last * guess).inverse() * pose;
    auto update = [&](AdaptiveThreshold& t, double lever) {
      if (lever > 0) t.update(deviation, lever);
    };
    if (o_.adaptive_threshold) update(threshold_, o_.max_range > 0 ? o_.max_range : rangeQuantile(scan, 0.95));
    if (poses_.size() == 1 && !prior && o_.constant_velocity) deviation.topRightCorner<3, 1>().setZero();
    update(prediction_error_, median_range);
  }
  // Diagnostics against this frame's target, kept out of the latency: a search pass each.
  const auto diagnostics = std::chrono::steady_clock::now();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FrameResult r{};
  r.frame = index;
  r.registered = ok;
  r.stop = why;
  r.iterations = icp_.getIterations();
  r.aligns = aligns_;
  r.source_points = source_points_;
  r.coarse_points = coarse_source_ ? coarse_source_->size() : 0;
  r.converged = ok && icp_.hasConverged();
  r.fitness = ok && o_.fitness ? icp_.getFitnessScore() : nan;
  r.rmse = ok ? std::sqrt(icp_.getFitnessScore(distance * distance)) : nan;
  r.max_correspondence_distance = distance;
  r.conditioning = icp_.getConditioning();
  if (ok && o_.covariance) r.covariance = icp_.getCovariance();
  r.motion = motion;
  const double diagnostics_ms = msSince(diagnostics);

  // Update: the new scan becomes (part of) the next target.
  const auto t = std::chrono::steady_clock::now();
  r.target_points = local ? target_->size() : target_points_;
  // A frame posed by the prediction stays out of the map (a misplaced scan
  // would misplace the next ones); frame to frame it is the next target all
  // the same, as the next motion is measured from it.
  if (ok || !local) keepAsTarget(scan, std::move(thinned), pose);
  r.map_ms = map_ms + (local ? msSince(t) : 0);
  poses_.push_back(pose);
  velocity_ = motion;
  r.latency_ms = msSince(start) - diagnostics_ms;
  frames_.push_back(r);
  return pose;
}

Pose Odometry::predictedMotion(std::optional<double> stamp) const {
  if (!o_.by_time || !stamp || !last_stamp_ || !last_gap_ || !(*last_gap_ > 0)) return velocity_;
  const double ratio = (*stamp - *last_stamp_) / *last_gap_;
  if (!(ratio < 1 - 1e-4)) return velocity_;  // no farther than the last step; a steady rate's jitter is 1
  return scaledMotion(velocity_, std::max(ratio, 0.0));
}

std::optional<Pose> Odometry::bestRoute(const Pose& prediction, const Pose& still, double distance,
                                        std::optional<double> coarse_distance, double lever, StopReason& why) {
  auto failed = [&] {
    why = icp_.getStopReason();
    return why == StopReason::NotEnoughCorrespondences || why == StopReason::Degenerate;
  };
  // A stage at k times the distance converges at steps k times as long (the
  // transformation epsilon, a squared length, times k^2): the fine stage refines it.
  // The ICP gets its own epsilon back however the routes end (an align may throw).
  struct EpsilonKept {
    IterativeClosestPoint& icp;
    const double epsilon;
    ~EpsilonKept() { icp.setTransformationEpsilon(epsilon); }
  } kept{icp_, icp_.getTransformationEpsilon()};
  const bool poor = coarse_distance.has_value();
  const double coarse = coarse_distance.value_or(distance);
  const std::size_t stride = std::clamp<std::size_t>(source_points_ / kCoarsePoints, 1, kCoarseStride);
  coarse_source_.reset();
  if (poor && stride > 1) {
    auto share = std::make_shared<PointCloud>();
    for (std::size_t i = 0; i < source_->size(); i += stride) share->push_back(source_->point(i));
    coarse_source_ = std::move(share);
  }
  const PointCloud* aligned = source_.get();  // what the ICP holds
  auto alignAt = [&](const Pose& from, double d) {
    const std::shared_ptr<const PointCloud>& points = coarse_source_ && d != distance ? coarse_source_ : source_;
    if (points.get() != aligned) icp_.setInputSource(points), aligned = points.get();
    icp_.setMaxCorrespondenceDistance(d);
    icp_.setTransformationEpsilon(kept.epsilon * (d / distance) * (d / distance));
    icp_.setTransformationMatrix(from.cast<float>());
    ++aligns_;
    return Pose(icp_.align().cast<double>());
  };
  struct Route {
    Pose start;
    bool coarse;
  };
  // Where the prediction's measured error exceeds the max distance: coarse then fine, from the
  // prediction and from the last pose (no motion: a handheld sensor's swing reverses), and straight
  // from the prediction (a coarse pass may slide on its large threshold) unless the first two agree.
  // Else straight from the prediction, and from the last pose only should that fail (the prediction
  // may be what failed).
  const bool moved = !prediction.isApprox(still, 0);
  std::vector<Route> routes;
  if (poor) routes.push_back({prediction, true});
  if (poor && moved) routes.push_back({still, true});
  routes.push_back({prediction, false});
  if (!poor && moved) routes.push_back({still, false});
  std::optional<Pose> best;
  double best_fit = INFINITY;
  bool best_is_last = false;  // the ICP holds the best route's alignment (its iterations, covariance)
  std::vector<Pose> found;    // the routes' poses, in turn
  for (const Route& r : routes) {
    if (!poor && best) break;  // the fallback only where the prediction failed
    // Two starts, the prediction and no motion, that reach one pose: a wide basin, the pose found.
    if (found.size() == 2 && sameWithin(found[0], found[1], kRoutesAgree * distance, lever)) break;
    Pose from = r.start;
    if (r.coarse) {
      from = alignAt(r.start, coarse);
      if (failed() || !from.allFinite()) continue;
    }
    const Pose pose = alignAt(from, distance);
    best_is_last = false;
    if (failed() || !pose.allFinite()) continue;
    const double fit = poor ? truncatedFit(distance) : 0;  // one route to take: nothing to compare
    found.push_back(pose);
    if (!best || fit < best_fit) best = pose, best_fit = fit, best_is_last = true;
  }
  if (best && !best_is_last) {  // one short alignment from it: its state in the ICP
    const Pose again = alignAt(*best, distance);
    if (failed() || !again.allFinite()) return std::nullopt;
    best = again;
  }
  if (aligned != source_.get()) icp_.setInputSource(source_);  // every route failed in its coarse stage
  return best;
}

std::optional<double> Odometry::coarseDistance(double distance) const {
  const double coarse = 3.0 * prediction_error_.sigma();
  if (o_.coarse_to_fine && prediction_error_.samples() > 0 && coarse > distance) return coarse;
  return std::nullopt;
}

double Odometry::truncatedFit(double distance) {
  const Correspondences near = icp_.getCorrespondences();
  double sum = 0;
  for (const Correspondence& c : near) sum += c.squared_distance;
  return sum + double(source_points_ - std::min(near.size(), source_points_)) * distance * distance;
}

std::size_t Odometry::unregisteredFrames() const {
  return std::size_t(std::count_if(frames_.begin(), frames_.end(), [](const FrameResult& f) { return !f.registered; }));
}

void Odometry::keepAsTarget(const PointCloud& scan, PointCloud thinned, const Pose& pose) {
  if (o_.map == MapMode::Frame) {
    icp_.setInputTarget(scan);
    target_points_ = scan.size();
    return;
  }
  // Entered at the next frame, beside its source's preparation: the same map
  // then, and the pose is out sooner.
  pending_ = std::make_unique<Pending>(Pending{std::move(thinned), pose});
  if (o_.with_last_scan) last_scan_world_ = transformed(scan, pose.cast<float>());
}

void Odometry::applyPendingUpdate() const {
  if (!pending_) return;
  map_.update(transformed(pending_->thinned, pending_->pose.cast<float>()), pending_->pose.topRightCorner<3, 1>());
  pending_.reset();
}

const LocalMap& Odometry::localMap() const {
  applyPendingUpdate();
  return map_;
}

std::size_t lastFrameOf(std::size_t first, std::size_t last, const Sequence& seq, const std::string& who) {
  const std::size_t end = seq.scans.empty() ? 0 : std::min(last, seq.scans.size() - 1);
  if (!seq.scans.empty() && first < end) return end;
  const std::string asked =
      last == std::numeric_limits<std::size_t>::max() ? std::string("the end") : std::to_string(last);
  throw std::invalid_argument(who + " needs at least two frames; frames " + std::to_string(first) + " to " + asked +
                              " asked, sequence " + seq.name + " has " + std::to_string(seq.scans.size()) +
                              (seq.scans.empty() ? "" : " (0 to " + std::to_string(seq.scans.size() - 1) + ")"));
}

OdometryResult runOdometry(const Sequence& seq, IterativeClosestPoint& icp, const OdometryOptions& o,
                           const std::function<void(std::size_t, std::size_t)>& progress) {
  const std::size_t last = lastFrameOf(o.first, o.last, seq, "fpps: odometry");
  Odometry odometry(icp, o);
  std::vector<double> stamps;
  std::optional<double> previous_time;
  std::optional<std::int64_t> first_stamp_ns;
  for (std::size_t i = o.first; i <= last; ++i) {
    const StampedScan scan = seq.readScan(i);
    std::optional<double> time, since_first;  // since_first: in ns before seconds, exact at any epoch
    if (scan.stamp_ns) {
      if (!first_stamp_ns) first_stamp_ns = *scan.stamp_ns;
      time = double(*scan.stamp_ns) * 1e-9;
      since_first = double(*scan.stamp_ns - *first_stamp_ns) * 1e-9;
    } else if (i < seq.times.size()) {
      time = since_first = seq.times[i];
    }
    std::optional<Pose> prior;
    if (o.prior && i > o.first) prior = o.prior->motion(i, previous_time, time);
    odometry.registerFrame(scan.points, scan.times, prior, since_first);
    if (scan.stamp_ns) stamps.push_back(*time);
    previous_time = time;
    if (progress && i > o.first) progress(i - o.first, last - o.first);
  }
  const std::size_t n = odometry.poses().size();
  if (stamps.size() != n && seq.times.size() >= o.first + n)
    stamps.assign(seq.times.begin() + long(o.first), seq.times.begin() + long(o.first + n));
  return {odometry.poses(), odometry.frames(), stamps.size() == n ? stamps : std::vector<double>{},
          odometry.sparseMapHint()};
}

Trajectory toCameraPoses(const Trajectory& velodyne, const Eigen::Matrix4d& Tr, const Pose& first) {
  Trajectory out;
  const Pose Tr_inv = Tr.inverse();
  for (const Pose& V : velodyne) out.push_back(first * Tr * V * Tr_inv);
  return out;
}

std::string Odometry::sparseMapHint() const {
  const double radius = icp_.getNormalOptions().radius;
  if (o_.map != MapMode::Local || icp_.getMethod() != Method::PointToPlane || o_.map_voxel <= radius) return "";
  std::ostringstream s;
  s << " (point-to-plane: scans enter the map thinned to one point per " << o_.map_voxel
    << " m voxel, but a target normal needs neighbours within the normal radius, " << radius
    << " m: lower the map voxel or raise the radius)";
  return s.str();
}

}  // namespace fpps
