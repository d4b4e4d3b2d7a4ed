#pragma once
// LiDAR odometry on any backend, one scan at a time: predict (constant
// velocity, or a motion prior), deskew, sample, register against the previous scan or a local
// map, update. runOdometry drives it along a sequence.
#include <functional>
#include <limits>
#include <memory>
#include <optional>

#include "fpps/adaptive_threshold.h"
#include "fpps/icp.h"
#include "fpps/local_map.h"
#include "fpps/motion_prior.h"
#include "fpps/sequence.h"

namespace fpps {

enum class MapMode {
  Frame,  // the previous (deskewed) scan, whole
  Local,  // a voxel map of the previous scans, in the world frame
};

struct OdometryOptions {
  std::size_t sample = kPaperSample;  // source points per frame (0: all)
  // One source point per voxel of this size (m) before sampling; 0: none;
  // < 0: the measured defaults, 1 m against the local map, none frame to frame.
  double source_voxel = -1;
  bool constant_velocity = true;  // initial guess: the previous frame's motion (else the identity)
  bool deskew = false;  // motion-compensate each scan: by its points' capture times, else azimuth (KITTI's raw scans)
  MapMode map = MapMode::Local;     // measured best on the real drive and the synthetic sequence (docs/odometry.md)
  LocalMapOptions local_map;        // MapMode::Local
  bool with_last_scan = false;      // the local map plus the previous scan at full resolution
  double map_voxel = 0.4;           // a scan enters the map downsampled to voxels of this size (m)
  bool adaptive_threshold = false;  // max correspondence distance 3 sigma of the model deviation (KISS-ICP)
  // The model deviation's parameters (m): the first sigma, the least motion
  // that counts, and the range its rotation is measured at (0: from each
  // scan, its 95th percentile range for the adaptive threshold, its median
  // for the coarse stage; KISS-ICP: 100).
  double initial_sigma = kAdaptiveInitialSigma, min_motion = kAdaptiveMinMotion, max_range = 0.0;
  // Where the prediction's recent error (3 sigma of the model deviation over
  // the latest kPredictionWindow frames) exceeds the max correspondence
  // distance, a first alignment at 3 sigma brings the scan within it (a
  // handheld sensor turning 5-15 degrees between keyframes); KITTI's
  // predictions stay well within 1 m and skip it.
  bool coarse_to_fine = true;
  // Constant velocity in time where the frames have stamps: the last motion
  // scaled by this gap over the last, at most 1 (keyframes taken by distance
  // after a stop move no farther); by frame without stamps.
  bool by_time = true;
  bool fitness = false;     // fill FrameResult::fitness (PCL's score: an unbounded pass, a k-d tree per target)
  bool covariance = false;  // fill FrameResult::covariance (one more pass, kept out of the latency)
  std::size_t first = 0, last = std::numeric_limits<std::size_t>::max();  // frames [first, last] (runOdometry)
  // runOdometry: each frame's prediction from these poses in place of constant velocity (none: null).
  std::shared_ptr<const MotionPrior> prior;
};

// A frame whose point-to-plane system's conditioning ratio is below this is
// weakly constrained: some motion rests on the prediction more than on the
// scan. Chosen between a bare corridor's frames and those of streets, KITTI
// and the synthetic sensors (docs/odometry.md, "Other sensors and places").
constexpr double kWeakConditioning = 0.004;

// The coarse stage follows the prediction's error over this many of the
// latest frames: a bad start (the first motion, predicted by no velocity)
// or a stretch of swings fades out instead of lasting the whole run.
constexpr std::size_t kPredictionWindow = 10;

// Two coarse-to-fine routes whose poses move a point at the median range by
// less than this share of the max distance found the same pose: the third
// route, straight from the prediction, is skipped.
constexpr double kRoutesAgree = 0.01;

// The coarse stage aligns every kCoarseStride-th source point, as long as
// that leaves kCoarsePoints (fewer: a smaller stride, down to every point): it
// needs the basin, not the precision the fine stage brings.
constexpr std::size_t kCoarseStride = 4;
constexpr std::size_t kCoarsePoints = 64;

struct FrameResult {
  std::size_t frame;  // the frame
  // False: registration failed (StopReason in `stop`: too few or degenerate
  // correspondences, from the prediction and from the last pose): the frame
  // is posed by the prediction and does not enter the map.
  bool registered = true;
  StopReason stop = StopReason::NotStarted;
  double latency_ms;  // the whole frame: deskew, sampling, align (target preparation included), map update
  double map_ms;      // of it: the map's update and the target's setting, beside the source's (0 frame to frame)
  int iterations;     // of the frame's last align
  int aligns = 0;     // the aligns it took: one, or the coarse-to-fine routes'
  std::size_t source_points = 0;  // aligned: the sampled source
  std::size_t coarse_points = 0;  // of them, the coarse stage's (0: no coarse stage)
  bool converged;
  double fitness;                      // PCL's getFitnessScore()
  double rmse;                         // inlier RMSE within the max correspondence distance (the paper's RMSE)
  double max_correspondence_distance;  // used for this frame (adaptive or fixed)
  std::size_t target_points;           // the target's: the map (with the last scan if kept) or the previous scan
  Conditioning conditioning;           // point-to-plane: how well the registration fixed each motion
  EstimateCovariance covariance;       // of the frame's registration, where asked (covariance.h)
  bool weaklyConstrained() const { return conditioning.ratio < kWeakConditioning; }
  Pose motion;  // maps this frame's points into the previous frame's
};

class Odometry {
 public:
  // `icp` carries the backend and the ICP settings (method, max distance, ...);
  // it must outlive the Odometry.
  Odometry(IterativeClosestPoint& icp, const OdometryOptions& options = {});
  // Registers the next scan (sensor frame) and returns its pose, world <-
  // sensor; the first scan defines the world. A scan that cannot be
  // registered is posed by the prediction and flagged
  // (FrameResult::registered); only invalid arguments throw.
  // `times`, one per point of the scan (s, any origin), are its points'
  // capture times for the deskew; without them it goes by azimuth.
  // `prior`, the motion since the previous scan from another source (IMU,
  // wheels, GNSS; it maps this scan's points into the previous scan's frame,
  // as FrameResult::motion), is the prediction in place of constant velocity.
  // `stamp` (s, any origin), the scan's time, makes constant velocity go by time.
  Pose registerFrame(const PointCloud& scan, const std::vector<float>& times = {},
                     const std::optional<Pose>& prior = std::nullopt, std::optional<double> stamp = std::nullopt);
  const Trajectory& poses() const { return poses_; }
  const std::vector<FrameResult>& frames() const { return frames_; }
  const LocalMap& localMap() const;  // with the latest scan entered
  const OdometryOptions& options() const { return o_; }
  std::size_t unregisteredFrames() const;  // frames posed by the prediction
  // Why point-to-plane may find no normals in the map ("" when not that):
  // for the message on a frame that failed to register.
  std::string sparseMapHint() const;

 private:
  // The constant-velocity guess for a scan at `stamp`.
  Pose predictedMotion(std::optional<double> stamp) const;
  // Aligns the source along each route (from the prediction or the last
  // pose `still`, coarse then fine or straight) the prediction's measured
  // error calls for and returns the best fit's pose; none when every route
  // failed (`why` says how).
  // `coarse_distance`: the coarse stage's, where one runs (coarseDistance);
  // `lever`: the scan's median range, where routes are compared.
  std::optional<Pose> bestRoute(const Pose& prediction, const Pose& still, double distance,
                                std::optional<double> coarse_distance, double lever, StopReason& why);
  // The coarse stage's distance where the prediction's measured error calls for one.
  std::optional<double> coarseDistance(double distance) const;
  // The ICP's final pose scored as a truncated square: each source point's
  // squared distance to its nearest target point, at most distance^2.
  double truncatedFit(double distance);
  // The registered scan becomes the next target: itself, or its part of the
  // map (`thinned`: the scan in map voxels).
  void keepAsTarget(const PointCloud& scan, PointCloud thinned, const Pose& pose);
  // The latest scan's share of the map (map voxels, its pose), entered when
  // the map is next needed.
  struct Pending {
    PointCloud thinned;
    Pose pose;
  };
  void applyPendingUpdate() const;
  IterativeClosestPoint& icp_;
  OdometryOptions o_;
  mutable LocalMap map_;
  mutable std::unique_ptr<Pending> pending_;
  AdaptiveThreshold threshold_;         // KISS-ICP's, over every frame: the adaptive max distance
  AdaptiveThreshold prediction_error_;  // over the latest frames: where the coarse stage runs
  double fixed_distance_;
  Trajectory poses_;
  std::vector<FrameResult> frames_;
  Pose velocity_ = Pose::Identity();
  std::optional<double> last_stamp_, last_gap_;  // the last scan's time, and the gap before it
  std::size_t target_points_ = 0;                // frame to frame: the previous scan's
  std::size_t source_points_ = 0;                // this frame's
  int aligns_ = 0;                               // this frame's
  PointCloud last_scan_world_;
  std::shared_ptr<const PointCloud> source_, coarse_source_;  // this frame's, and its share for the coarse stage
  std::shared_ptr<PointCloud> target_, spare_target_;         // the map's points: this frame's target, the last one's
};

struct OdometryResult {
  Trajectory velodyne_poses;  // world <- Velodyne, starting at the identity
  std::vector<FrameResult> frames;
  std::vector<double> times;  // each pose's time (s): the scans' stamps, else times.txt's, else empty
  std::string failure_hint;   // Odometry::sparseMapHint(), for the frames that failed to register
};

// The last frame of [first, last] in the sequence (a range past the end ends
// at its last frame); throws std::invalid_argument when fewer than two frames
// are left, naming them: "<who> needs at least two frames; frames 7 to 9
// asked, sequence 00 has 4 (0 to 3)".
std::size_t lastFrameOf(std::size_t first, std::size_t last, const Sequence& seq, const std::string& who);

// `progress(done, total)` is called after each frame. Throws on unreadable
// scans (odometry cannot continue then); frames that fail to register are
// flagged in the result and the run goes on.
OdometryResult runOdometry(const Sequence& sequence, IterativeClosestPoint& icp, const OdometryOptions& options,
                           const std::function<void(std::size_t, std::size_t)>& progress = {});

// Velodyne poses to KITTI camera poses P = Tr V Tr^-1, anchored at `first`
// (the ground truth's first camera pose, or the identity).
Trajectory toCameraPoses(const Trajectory& velodyne, const Eigen::Matrix4d& velo_to_cam, const Pose& first);

}  // namespace fpps
