#include "fpps/icp.h"

#include <Eigen/LU>
#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "cloud/both_at_once.h"
#include "cloud/target_grid.h"
#include "estimation/cost.h"
#include "estimation/target_normals.h"
#include "registration/anderson.h"
#include "registration/phase_clock.h"

namespace fpps {

namespace {
// A rigid motion: finite, bottom row (0 0 0 1), R^T R = I and det R = +1 (to float precision).
void checkRigid(const Eigen::Matrix4f& T) {
  if (!T.allFinite()) throw std::invalid_argument("fpps: initial transformation has non-finite entries");
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>().cast<double>();
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orth > 1e-3 || R.determinant() < 0 || T.row(3) != Eigen::RowVector4f(0, 0, 0, 1))
    throw std::invalid_argument("fpps: initial transformation is not a rigid motion (|R^T R - I| = " +
                                std::to_string(orth) + ", det R = " + std::to_string(R.determinant()) + ")");
}

}  // namespace

IterativeClosestPoint::IterativeClosestPoint() : IterativeClosestPoint(defaultBackendName()) {}
IterativeClosestPoint::IterativeClosestPoint(const std::string& backend, const BackendOptions& options)
    : IterativeClosestPoint(makeBackend(backend, options)) {
  backend_options_ = options;
}
IterativeClosestPoint::IterativeClosestPoint(std::unique_ptr<Backend> backend)
    : backend_(std::move(backend)),
      target_normals_(std::make_unique<TargetNormals>()),
      cost_(makeCost(settings_.method)) {
  if (!backend_) throw std::invalid_argument("fpps: null backend");
}
IterativeClosestPoint::~IterativeClosestPoint() = default;
IterativeClosestPoint::IterativeClosestPoint(IterativeClosestPoint&&) noexcept = default;
IterativeClosestPoint& IterativeClosestPoint::operator=(IterativeClosestPoint&&) noexcept = default;

void IterativeClosestPoint::hardwareInitialize() {
  if (initialized_) return;
  backend_->initialize();
  initialized_ = true;
}

void IterativeClosestPoint::hardwareInitialize(const std::string& binary_path) {
  BackendOptions options = backend_options_;  // the device, search, variant ... the ICP was made with
  options.binary = binary_path;
  backend_ = makeBackend(backend_->name(), options);
  backend_options_ = options;
  initialized_ = false;
  source_dirty_ = have_source_;
  target_dirty_ = have_target_;
  grid_current_ = false;
  hardwareInitialize();
}

void IterativeClosestPoint::setInputSource(const PointCloud& cloud) {
  source_->set(cloud, "source");
  have_source_ = source_dirty_ = true;
}
void IterativeClosestPoint::setInputTarget(const PointCloud& cloud) {
  target_->set(cloud, "target");
  target_normals_->invalidate();
  have_target_ = target_dirty_ = true;
  grid_current_ = false;
}

void IterativeClosestPoint::setInputSource(PointCloud&& cloud) {
  source_->set(std::move(cloud), "source");
  have_source_ = source_dirty_ = true;
}

void IterativeClosestPoint::setInputTarget(PointCloud&& cloud) {
  target_->set(std::move(cloud), "target");
  target_normals_->invalidate();
  have_target_ = target_dirty_ = true;
  grid_current_ = false;
}

void IterativeClosestPoint::setInputSource(std::shared_ptr<const PointCloud> cloud) {
  source_->set(std::move(cloud), "source");
  have_source_ = source_dirty_ = true;
}

void IterativeClosestPoint::setInputTarget(std::shared_ptr<const PointCloud> cloud) {
  target_->set(std::move(cloud), "target");
  target_normals_->invalidate();
  have_target_ = target_dirty_ = true;
  grid_current_ = false;
}

void IterativeClosestPoint::setTargetNormals(const std::vector<Eigen::Vector3f>& normals) {
  target_normals_->setGiven(normals);
}

void IterativeClosestPoint::setNormalOptions(const NormalOptions& o) {
  settings_.normals = o;
  target_normals_->invalidate();
}

void IterativeClosestPoint::setSettings(const IcpSettings& s) {
  const IcpSettings before = settings_;
  try {
    applySettings(s);
  } catch (const std::invalid_argument&) {
    applySettings(before);  // valid: nothing half set
    throw;
  }
}

void IterativeClosestPoint::applySettings(const IcpSettings& s) {
  setMaxCorrespondenceDistance(s.max_correspondence_distance);
  setMaxIterationCount(s.max_iterations);
  setTransformationEpsilon(s.transformation_epsilon);
  setTransformationRotationEpsilon(s.rotation_epsilon);
  setEuclideanFitnessEpsilon(s.euclidean_fitness_epsilon);
  setStopAlternating(s.stop_alternating);
  setMethod(s.method);
  const NormalOptions& n = settings_.normals;
  if (!(s.normals.radius > 0)) throw std::invalid_argument("fpps: normal radius must be > 0");
  if (s.normals.neighbors < 0 || s.normals.neighbors == 1 || s.normals.neighbors == 2)
    throw std::invalid_argument("fpps: normal neighbors must be 0 (the radius) or at least 3");
  if (n.radius != s.normals.radius || n.neighbors != s.normals.neighbors ||
      n.min_neighbors != s.normals.min_neighbors || n.threads != s.normals.threads ||
      n.viewpoint != s.normals.viewpoint)
    setNormalOptions(s.normals);  // the same options keep the normals estimated with them
  setHuberThreshold(s.huber);
  setAndersonAcceleration(s.anderson);
  setGicpOptions(s.gicp);
}

void IterativeClosestPoint::setMethod(Method m) {
  if (m == settings_.method) return;  // the same cost keeps what it computed
  cost_ = makeCost(m);
  settings_.method = m;
}

void IterativeClosestPoint::setGicpOptions(const GicpOptions& o) {
  if (o.neighbors < kMinGicpNeighbors || o.neighbors > kMaxGicpNeighbors)
    throw std::invalid_argument("fpps: GICP needs " + std::to_string(kMinGicpNeighbors) + " to " +
                                std::to_string(kMaxGicpNeighbors) + " neighbours per covariance (got " +
                                std::to_string(o.neighbors) + ")");
  if (!(o.epsilon > 0 && o.epsilon <= 1)) throw std::invalid_argument("fpps: GICP epsilon must be in (0, 1]");
  if (o.optimizer_iterations < 1) throw std::invalid_argument("fpps: GICP optimizer iterations must be at least 1");
  settings_.gicp = o;
}

void IterativeClosestPoint::setMaxCorrespondenceDistance(double d) {
  if (!(d > 0))
    throw std::invalid_argument("fpps: max correspondence distance must be positive (got " + std::to_string(d) + ")");
  settings_.max_correspondence_distance = d;
}

void IterativeClosestPoint::setMaxIterationCount(int n) {
  if (n < 1)
    throw std::invalid_argument("fpps: max iteration count must be at least 1 (got " + std::to_string(n) + ")");
  settings_.max_iterations = n;
}

void IterativeClosestPoint::setTransformationEpsilon(double e) {
  if (!(e >= 0)) throw std::invalid_argument("fpps: transformation epsilon must be >= 0");
  settings_.transformation_epsilon = e;
}

void IterativeClosestPoint::setTransformationRotationEpsilon(double c) {
  if (!(c >= 0 && c <= 1)) throw std::invalid_argument("fpps: rotation epsilon is a cosine in [0, 1]");
  settings_.rotation_epsilon = c;
}

void IterativeClosestPoint::setAndersonAcceleration(int history) {
  if (history < 0 || history > kMaxAndersonHistory)
    throw std::invalid_argument("fpps: Anderson acceleration history must be 0 (off) to " +
                                std::to_string(kMaxAndersonHistory) + " (got " + std::to_string(history) + ")");
  settings_.anderson = history;
}

void IterativeClosestPoint::setHuberThreshold(double delta) {
  if (!(delta >= 0) || !std::isfinite(delta))
    throw std::invalid_argument("fpps: Huber threshold must be finite and >= 0 (0: none)");
  settings_.huber = delta;
}

void IterativeClosestPoint::setEuclideanFitnessEpsilon(double e) {
  if (std::isnan(e)) throw std::invalid_argument("fpps: euclidean fitness epsilon is NaN");
  settings_.euclidean_fitness_epsilon = e;
}

void IterativeClosestPoint::prepare(AlignProfile& into) {
  if (!have_source_ || source_->finite().empty())
    throw std::invalid_argument(have_source_ ? "fpps: source cloud has no finite points (" +
                                                   std::to_string(source_->given().size()) + " given)"
                                             : "fpps: no source cloud set");
  if (!have_target_ || target_->finite().empty())
    throw std::invalid_argument(have_target_ ? "fpps: target cloud has no finite points (" +
                                                   std::to_string(target_->given().size()) + " given)"
                                             : "fpps: no target cloud set");
  hardwareInitialize();
  PhaseClock clock;  // a phase with nothing to do takes no time
  if (target_dirty_) cost_->targetChanged();
  if (source_dirty_) cost_->sourceChanged();
  // The target model: its grid for this distance, what the cost asks of
  // the target, handed to the backend whole.
  const double max_sq = settings_.max_correspondence_distance * settings_.max_correspondence_distance;
  bool model_changed = target_dirty_ || model_.cost != cost_->fusedPass();
  if (!grid_current_ || (backend_->searchesGrid() && model_.max_squared_distance != max_sq)) {
    buildModelGrid(max_sq);
    into.search_prep_ms = clock.lap();
    model_changed = true;
  }
  const CostSettings settings = costSettings();
  if (cost_->prepare({*backend_, *source_, *target_, model_, *target_normals_, settings}, model_)) model_changed = true;
  into.normals_ms = clock.lap();
  model_.cost = cost_->fusedPass();
  if (model_changed) {
    backend_->setTarget(model_);
    into.target_ms = clock.lap();
  }
  if (source_dirty_) {
    backend_->setSource(source_->finite());
    into.source_ms = clock.lap();
  }
  target_dirty_ = source_dirty_ = false;
}

void IterativeClosestPoint::prepareTargetGrid(double max_correspondence_distance) {
  if (grid_current_ || !have_target_ || target_->finite().empty()) return;
  hardwareInitialize();
  if (backend_->searchesGrid()) buildModelGrid(max_correspondence_distance * max_correspondence_distance);
}

std::shared_ptr<const TargetGrid> IterativeClosestPoint::targetGridFor(double max_sq, int reach,
                                                                       TargetGrid memory) const {
  std::string why;  // the backend meets it again, falls back and reports it
  return searchGridFor(target_->finite(), max_sq, reach, std::move(memory), why);
}

void IterativeClosestPoint::prepareTargetGrids(double first, double second) {
  if (first == second) return prepareTargetGrid(first);
  if (grid_current_ || !have_target_ || target_->finite().empty()) return;
  hardwareInitialize();
  if (!backend_->searchesGrid()) return;
  const double squared[2] = {first * first, second * second};
  // Each distance in the memory of the last target's grid for it, where there
  // is one; both reaches guessed from the last grids before either is taken.
  model_.points = &target_->finite();
  model_.other_grid.reset();
  std::shared_ptr<const TargetGrid> last[2] = {std::move(model_.grid), std::move(spare_grid_)};
  auto holds = [&](int i, int distance) { return last[i] && last[i]->radius == std::sqrt(squared[distance]); };
  if (holds(1, 0) || holds(0, 1)) std::swap(last[0], last[1]);
  int reach[2];
  for (int i = 0; i < 2; ++i)
    reach[i] = reachGuess(std::sqrt(squared[i]), last[i] ? *last[i] : TargetGrid{}, last[1 - i].get());
  TargetGrid memory[2] = {recycle(last[0]), recycle(last[1])};
  std::shared_ptr<const TargetGrid> built[2];
  auto build = [&](int i) { built[i] = targetGridFor(squared[i], reach[i], std::move(memory[i])); };
  bothAtOnce([&] { build(0); }, [&] { build(1); });
  model_.grid = std::move(built[0]);
  model_.max_squared_distance = squared[0];
  spare_grid_ = std::move(built[1]);
  spare_holds_target_ = true;
  model_.other_grid = spare_grid_;
  grid_current_ = true;
}

void IterativeClosestPoint::buildModelGrid(double max_sq) {
  model_.points = &target_->finite();
  model_.other_grid.reset();  // (not to hold the spare's memory)
  // The same target again at the distance the spare grid was built for (odometry's coarse and fine
  // passes in turn): that grid, the same bits a rebuild would give.
  if (grid_current_ && spare_grid_ && spare_grid_->radius == std::sqrt(max_sq) && spare_holds_target_) {
    std::swap(model_.grid, spare_grid_);
  } else {
    spare_holds_target_ = grid_current_ && model_.grid;  // the grid about to be the spare is this target's
    TargetGrid memory = recycle(spare_grid_);
    spare_grid_ = std::move(model_.grid);
    if (backend_->searchesGrid()) {
      const int reach = reachGuess(std::sqrt(max_sq), memory, spare_grid_.get());
      model_.grid = targetGridFor(max_sq, reach, std::move(memory));
    }
  }
  model_.max_squared_distance = max_sq;
  if (spare_holds_target_) model_.other_grid = spare_grid_;
  grid_current_ = true;
}

Eigen::Matrix4f IterativeClosestPoint::align() {
  checkRigid(guess_);
  profile_ = AlignProfile();
  prepare(profile_);
  const SearchCounts counts_before = backend_->searchCounts();
  const double max_sq = settings_.max_correspondence_distance * settings_.max_correspondence_distance;
  ConvergenceCheck convergence(ConvergenceCriteria::fromIcpParameters(
      settings_.max_iterations, settings_.transformation_epsilon, settings_.rotation_epsilon,
      settings_.euclidean_fitness_epsilon, settings_.stop_alternating));

  final_ = guess_.cast<double>();
  last_increment_.setIdentity();
  iterations_ = 0;
  conditioning_ = Conditioning{};
  reason_ = StopReason::NotConverged;
  PhaseClock clock;
  AndersonAcceleration anderson(settings_.anderson);
  Eigen::Matrix4d plain = final_;  // the plain step an extrapolated pose replaced
  double mse_before = DBL_MAX;     // at the pose the last accepted step started from
  bool extrapolated = false;
  const CostSettings settings = costSettings();
  const CostInputs in{*backend_, *source_, *target_, model_, *target_normals_, settings};
  const auto searched = [&] { profile_.search_ms += clock.lap(); };
  while (reason_ == StopReason::NotConverged) {
    const CostStep step = cost_->step(in, final_, max_sq, searched);
    if (step.conditioning) conditioning_ = *step.conditioning;
    const bool failed = step.correspondences < 3 || step.degenerate;
    if (extrapolated && (failed || !(step.mse <= mse_before))) {  // the extrapolation fits worse: the plain step
      final_ = plain;
      anderson.reset();
      extrapolated = false;
      if (++iterations_ >= settings_.max_iterations) reason_ = StopReason::MaxIterations;
      profile_.solve_ms += clock.lap();
      continue;
    }
    if (failed) {
      reason_ = step.correspondences < 3 ? StopReason::NotEnoughCorrespondences : StopReason::Degenerate;
      break;
    }
    const Eigen::Matrix4d at = final_;
    final_ = step.increment * at;  // T <- D T
    last_increment_ = step.increment;
    mse_before = step.mse;
    ++iterations_;
    // Converge on the increment and on the change of the (pre-update) MSE.
    reason_ = convergence.update(iterations_, step.increment, step.mse);
    if (reason_ == StopReason::NotConverged && anderson.enabled()) {
      plain = final_;
      final_ = anderson.next(at, plain);
      extrapolated = true;
    }
    profile_.solve_ms += clock.lap();
  }
  profile_.iterations = iterations_;
  profile_.counts = backend_->searchCounts() - counts_before;
  return getFinalTransformation();
}

CostSettings IterativeClosestPoint::costSettings() const {
  CostSettings c;
  c.normals = hostNormalOptions();
  c.huber = settings_.huber;
  c.gicp = settings_.gicp;
  c.step_translation = settings_.transformation_epsilon;
  c.step_cosine = rotationThreshold(settings_.rotation_epsilon, settings_.transformation_epsilon);
  return c;
}

NormalOptions IterativeClosestPoint::hostNormalOptions() const {
  NormalOptions o = settings_.normals;
  if (o.threads == 0) o.threads = backend_options_.threads;
  return o;
}

const Normals& IterativeClosestPoint::getTargetNormals() {
  return target_normals_->known(*backend_);
}

Eigen::Matrix4f IterativeClosestPoint::align(PointCloud& output) {
  const Eigen::Matrix4f T = align();
  output = transformed(source_->given(), T);
  return T;
}

Eigen::Matrix4f IterativeClosestPoint::align(PointCloud& output, const Eigen::Matrix4f& guess) {
  setTransformationMatrix(guess);
  return align(output);
}

double IterativeClosestPoint::getFitnessScore(double max_range) {
  AlignProfile unused;
  prepare(unused);
  const Moments m = backend_->moments(final_.cast<float>(), max_range);
  return m.count ? m.meanSquaredDistance() : DBL_MAX;
}

Correspondences IterativeClosestPoint::getCorrespondences() {
  AlignProfile unused;
  prepare(unused);
  Correspondences c = backend_->correspondences(
      final_.cast<float>(), settings_.max_correspondence_distance * settings_.max_correspondence_distance);
  for (auto& x : c) x.source_index = static_cast<std::uint32_t>(source_->givenIndex(x.source_index));
  return c;
}

EstimateCovariance IterativeClosestPoint::getCovariance() {
  AlignProfile unused;
  prepare(unused);
  const double max_sq = settings_.max_correspondence_distance * settings_.max_correspondence_distance;
  const CostSettings settings = costSettings();
  return cost_->covariance({*backend_, *source_, *target_, model_, *target_normals_, settings}, final_, max_sq);
}

}  // namespace fpps
