#pragma once
// fpps::IterativeClosestPoint: point-to-point ICP with PCL 1.13's API names and
// semantics, its per-iteration work done by a selectable backend.
//
// Deliberate differences from PCL 1.13, each tested:
//  - The previous-iteration MSE is reset at every align(); PCL keeps it
//    between calls, so its first iteration of a second align() compares with
//    a stale value.
//  - Non-finite source and target points are skipped (PCL 1.13 does not check).
//  - Degenerate correspondences (rank < 2, rotation undetermined) stop the
//    loop with StopReason::Degenerate and hasConverged() == false.
//  - Clouds that are empty (after dropping non-finite points) and invalid
//    parameters throw std::invalid_argument naming the problem.
#include <Eigen/Core>
#include <cfloat>
#include <memory>
#include <string>
#include <vector>

#include "fpps/align_profile.h"
#include "fpps/backend.h"
#include "fpps/convergence.h"
#include "fpps/covariance.h"
#include "fpps/finite_cloud.h"
#include "fpps/fixed_point_moments.h"
#include "fpps/gicp.h"
#include "fpps/icp_settings.h"
#include "fpps/normals.h"
#include "fpps/plane_system.h"
#include "fpps/point_cloud.h"

namespace fpps {

class Cost;           // src/estimation/cost.h
struct CostSettings;  // src/estimation/cost.h
class TargetNormals;  // src/estimation/target_normals.h

class IterativeClosestPoint {
 public:
  // Backend named by FPPS_BACKEND, else "cpu".
  IterativeClosestPoint();
  explicit IterativeClosestPoint(const std::string& backend, const BackendOptions& options = {});
  explicit IterativeClosestPoint(std::unique_ptr<Backend> backend);
  ~IterativeClosestPoint();
  IterativeClosestPoint(IterativeClosestPoint&&) noexcept;
  IterativeClosestPoint& operator=(IterativeClosestPoint&&) noexcept;

  // Prepares the backend (OpenCL context and kernels, ...). Optional: align()
  // does it when needed. The overload loads a prebuilt program (.xclbin).
  void hardwareInitialize();
  void hardwareInitialize(const std::string& binary_path);

  // The initial guess, applied once to the source before the first search.
  void setTransformationMatrix(const Eigen::Matrix4f& guess) { guess_ = guess; }

  void setInputSource(const PointCloud& cloud);
  void setInputSource(PointCloud&& cloud);                       // takes the cloud over: one copy less
  void setInputSource(std::shared_ptr<const PointCloud> cloud);  // shared, as setInputTarget's below
  void setInputSource(const std::vector<Eigen::Vector3f>& points) { setInputSource(PointCloud(points)); }
  void setInputSource(const float* xyz, std::size_t n, std::size_t stride = 3) {
    setInputSource(PointCloud::fromBuffer(xyz, n, stride));
  }
  void setInputTarget(const PointCloud& cloud);
  void setInputTarget(PointCloud&& cloud);
  // Shares the cloud (PCL's ConstPtr): no copy of a large map; the caller
  // must not change it while this ICP holds it (until the next target).
  void setInputTarget(std::shared_ptr<const PointCloud> cloud);
  void setInputTarget(const std::vector<Eigen::Vector3f>& points) { setInputTarget(PointCloud(points)); }
  void setInputTarget(const float* xyz, std::size_t n, std::size_t stride = 3) {
    setInputTarget(PointCloud::fromBuffer(xyz, n, stride));
  }

  // Every setting at once (icp_settings.h), each checked as its setter
  // checks it; a new ICP starts from IcpSettings::pcl().
  void setSettings(const IcpSettings& s);
  const IcpSettings& getSettings() const { return settings_; }

  // Correspondences with distance > d are rejected (d > 0; default: none).
  void setMaxCorrespondenceDistance(double d);
  void setMaxIterationCount(int n);  // >= 1; default 10
  void setMaximumIterations(int n) { setMaxIterationCount(n); }
  // Converged when |dt|^2 <= e and cos(angle) >= the rotation threshold.
  void setTransformationEpsilon(double e);
  // A cosine; 0 (default) means 1 - transformation epsilon, as PCL 1.13.
  void setTransformationRotationEpsilon(double c);
  // Relative MSE change below which ICP stops (default: off).
  void setEuclideanFitnessEpsilon(double e);

  void setMethod(Method m);
  Method getMethod() const { return settings_.method; }
  // Point-to-plane: target normals are estimated (at the next align, timed as
  // preparation) with these options unless given with setTargetNormals, one
  // per point of the cloud passed to setInputTarget (zero or NaN: none).
  void setNormalOptions(const NormalOptions& o);
  const NormalOptions& getNormalOptions() const { return settings_.normals; }
  // Point-to-plane: a Huber robust kernel on the residuals n.(t - s) (m);
  // rows beyond it weigh delta / |residual| (iteratively reweighted least
  // squares, against outliers such as moving objects). 0 (default): PCL's
  // plain least squares.
  // Anderson acceleration of the iteration over the last `history` steps
  // (0, the default: off, PCL's plain ICP and its iteration counts). On,
  // it usually converges in fewer iterations to the same or a closer fit;
  // an extrapolated pose that fits worse than the pose before it is dropped
  // for the plain step (that search counts as an iteration).
  void setAndersonAcceleration(int history);
  int getAndersonAcceleration() const { return settings_.anderson; }
  void setHuberThreshold(double delta);
  double getHuberThreshold() const { return settings_.huber; }
  void setTargetNormals(const std::vector<Eigen::Vector3f>& normals);
  // Generalized-ICP: neighbours per covariance (>= 3), epsilon in (0, 1],
  // Gauss-Newton steps per search (>= 1). New options recompute both
  // clouds' covariances at the next align.
  void setGicpOptions(const GicpOptions& o);
  const GicpOptions& getGicpOptions() const { return settings_.gicp; }
  // The normals in use, per finite target point (w = 0 where there is none).
  // Estimated on the host, they are computed on demand, only where a
  // correspondence needed one (elsewhere still zero); a backend with its own
  // point-to-plane pass (opencl's grid) estimates all of them.
  const Normals& getTargetNormals();

  double getMaxCorrespondenceDistance() const { return settings_.max_correspondence_distance; }
  int getMaximumIterations() const { return settings_.max_iterations; }
  double getTransformationEpsilon() const { return settings_.transformation_epsilon; }
  void setStopAlternating(bool stop) { settings_.stop_alternating = stop; }
  bool getStopAlternating() const { return settings_.stop_alternating; }

  // Runs ICP; returns the final transform T = D_k ... D_1 * guess.
  Eigen::Matrix4f align();
  // As PCL: `output` receives the source moved by the final transform.
  Eigen::Matrix4f align(PointCloud& output);
  Eigen::Matrix4f align(PointCloud& output, const Eigen::Matrix4f& guess);

  Eigen::Matrix4f getFinalTransformation() const { return final_.cast<float>(); }
  Eigen::Matrix4f getLastIncrementalTransformation() const { return last_increment_.cast<float>(); }
  bool hasConverged() const { return isConverged(reason_); }
  StopReason getStopReason() const { return reason_; }
  // Point-to-plane: how well the last iteration's system fixed each motion
  // (ratio NaN for point-to-point, which does not measure it).
  const Conditioning& getConditioning() const { return conditioning_; }
  int getIterations() const { return iterations_; }
  // Mean squared nearest-neighbour distance over all finite source points
  // moved by the final transform, counting those with d^2 <= max_range (PCL).
  double getFitnessScore(double max_range = DBL_MAX);
  // Inlier correspondences at the final transform, with source indices into
  // the cloud given to setInputSource.
  Correspondences getCorrespondences();
  // What the final transform is worth: its covariance from the method's own
  // system at the solution (covariance.h), from one more pass; the same on
  // every backend.
  EstimateCovariance getCovariance();
  // Number of non-finite points dropped from the last source / target.
  std::size_t getSkippedSourcePoints() const { return source_->skipped(); }
  std::size_t getSkippedTargetPoints() const { return target_->skipped(); }

  // Builds the target's search grid for this max correspondence distance
  // now, where the backend searches one, rather than at the next align()'s
  // start (odometry builds it beside the source's preparation). Only the
  // target is read: nothing else may use this ICP meanwhile.
  void prepareTargetGrid(double max_correspondence_distance);
  // The same for two distances at once, one grid a thread (odometry's coarse
  // and fine stages); the next align() at either takes its grid, `first`'s
  // first. The same answers as grids built in turn.
  void prepareTargetGrids(double first, double second);

  // Milliseconds the last align() spent preparing the clouds (uploads, tree or
  // grid builds) before its first iteration; 0 when nothing had changed.
  double getLastPreparationMs() const { return profile_.preparationMs(); }
  // The last align()'s time phase by phase and what its searches did.
  const AlignProfile& getLastProfile() const { return profile_; }

  Backend& backend() { return *backend_; }
  // The options the backend was made with (hardwareInitialize(binary) keeps all but the binary).
  const BackendOptions& getBackendOptions() const { return backend_options_; }
  // What the backend was handed for the target (grid, cost, normals), as of the last align.
  const TargetModel& targetModel() const { return model_; }

 private:
  void prepare(AlignProfile& into);          // times its phases into `into`
  void applySettings(const IcpSettings& s);  // setSettings' setters, unguarded
  // What the cost reads of the settings (with the host's thread count).
  CostSettings costSettings() const;
  // The normal options with the host's thread count: NormalOptions::threads,
  // or where that is 0 the backend's (its options' threads; 0: all cores).
  NormalOptions hostNormalOptions() const;
  // The target model's grid for this distance, where the backend searches
  // one, in the memory of the grid two targets back (no one holds it now).
  void buildModelGrid(double max_sq);
  // The target's search grid for this distance at `reach`, in `memory`'s arrays (null where none can be built).
  std::shared_ptr<const TargetGrid> targetGridFor(double max_sq, int reach, TargetGrid memory) const;

  std::unique_ptr<Backend> backend_;
  BackendOptions backend_options_;  // as given (a backend passed whole: the defaults)
  bool initialized_ = false;
  // As given (for output) and their finite points; held apart so that what
  // points at them (normals on demand, covariances) follows a move.
  std::unique_ptr<FiniteCloud> source_ = std::make_unique<FiniteCloud>(), target_ = std::make_unique<FiniteCloud>();
  IcpSettings settings_ = IcpSettings::pcl();
  TargetModel model_;                              // handed to the backend whole
  std::shared_ptr<const TargetGrid> spare_grid_;   // the last target's, for its memory
  bool spare_holds_target_ = false;                // ... or this target's at another distance
  bool grid_current_ = false;                      // model_.grid (where any) is this target's
  std::unique_ptr<TargetNormals> target_normals_;  // the target's, for the costs that use them
  std::unique_ptr<Cost> cost_;                     // the method's (makeCost)
  bool source_dirty_ = false, target_dirty_ = false, have_source_ = false, have_target_ = false;

  Eigen::Matrix4f guess_ = Eigen::Matrix4f::Identity();

  Eigen::Matrix4d final_ = Eigen::Matrix4d::Identity(), last_increment_ = Eigen::Matrix4d::Identity();
  StopReason reason_ = StopReason::NotStarted;
  Conditioning conditioning_;
  int iterations_ = 0;
  AlignProfile profile_;
};

}  // namespace fpps
