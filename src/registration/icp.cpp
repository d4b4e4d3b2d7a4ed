#include "fpps/icp.h"

#include <Eigen/LU>
#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "backend/kernel_math.h"
#include "backend/target_grid.h"
#include "fpps/estimation.h"
#include "registration/anderson.h"
#include "registration/host_sums.h"
#include "registration/phase_clock.h"
#include "registration/target_normals.h"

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
  backend_threads_ = options.threads;
}
IterativeClosestPoint::IterativeClosestPoint(std::unique_ptr<Backend> backend)
    : backend_(std::move(backend)), target_normals_(std::make_unique<TargetNormals>()) {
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
  BackendOptions options;
  options.binary = binary_path;
  options.threads = backend_threads_;
  backend_ = makeBackend(backend_->name(), options);
  initialized_ = false;
  source_dirty_ = have_source_;
  target_dirty_ = have_target_;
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
}

void IterativeClosestPoint::setInputSource(PointCloud&& cloud) {
  source_->set(std::move(cloud), "source");
  have_source_ = source_dirty_ = true;
}

void IterativeClosestPoint::setInputTarget(PointCloud&& cloud) {
  target_->set(std::move(cloud), "target");
  target_normals_->invalidate();
  have_target_ = target_dirty_ = true;
}

void IterativeClosestPoint::setInputSource(std::shared_ptr<const PointCloud> cloud) {
  source_->set(std::move(cloud), "source");
  have_source_ = source_dirty_ = true;
}

void IterativeClosestPoint::setInputTarget(std::shared_ptr<const PointCloud> cloud) {
  target_->set(std::move(cloud), "target");
  target_normals_->invalidate();
  have_target_ = target_dirty_ = true;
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

void IterativeClosestPoint::setGicpOptions(const GicpOptions& o) {
  if (o.neighbors < 3)
    throw std::invalid_argument("fpps: GICP needs at least 3 neighbours per covariance (got " +
                                std::to_string(o.neighbors) + ")");
  if (!(o.epsilon > 0 && o.epsilon <= 1)) throw std::invalid_argument("fpps: GICP epsilon must be in (0, 1]");
  if (o.optimizer_iterations < 1) throw std::invalid_argument("fpps: GICP optimizer iterations must be at least 1");
  if (o.neighbors != settings_.gicp.neighbors) {
    source_planes_ = Normals();
    target_planes_.reset();
  }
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
  if (history < 0 || history > 16)
    throw std::invalid_argument("fpps: Anderson acceleration history must be 0 (off) to 16 (got " +
                                std::to_string(history) + ")");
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
  if (target_dirty_) target_planes_.reset();
  if (source_dirty_) source_planes_ = Normals();
  // The target model: its grid for this distance, the normals the cost
  // asks for, handed to the backend whole.
  const double max_sq = settings_.max_correspondence_distance * settings_.max_correspondence_distance;
  // Of the costs, only point-to-plane asks a backend for more (its normals).
  const bool plane = settings_.method == Method::PointToPlane;
  bool model_changed = target_dirty_ || (model_.cost == Method::PointToPlane) != plane;
  if (target_dirty_ || (backend_->searchesGrid() && model_.max_squared_distance != max_sq)) {
    buildModelGrid(max_sq);
    into.search_prep_ms = clock.lap();
    model_changed = true;
  }
  if (plane && target_normals_->dirty()) {
    target_normals_->prepare(*target_, hostNormalOptions(), model_);
    into.normals_ms = clock.lap();
    model_changed = true;
  }
  model_.cost = settings_.method;
  if (model_changed) {
    backend_->setTarget(model_);
    into.target_ms = clock.lap();
  }
  if (source_dirty_) {
    backend_->setSource(source_->finite());
    into.source_ms = clock.lap();
  }
  if (settings_.method == Method::Gicp) {  // each cloud's covariances once, whatever the backend
    const int threads = hostNormalOptions().threads;
    if (!target_planes_)
      target_planes_ = std::make_unique<NormalField>(target_->finite(), gicpPlaneOptions(settings_.gicp, threads));
    if (source_planes_.nxyz.empty()) source_planes_ = gicpPlanes(source_->finite(), settings_.gicp, threads);
    into.normals_ms += clock.lap();
  }
  target_dirty_ = source_dirty_ = false;
}

void IterativeClosestPoint::buildModelGrid(double max_sq) {
  model_.points = &target_->finite();
  // The same target again at the distance the spare grid was built for (odometry's coarse and fine
  // passes in turn): that grid, the same bits a rebuild would give.
  if (!target_dirty_ && spare_grid_ && spare_grid_->radius == std::sqrt(max_sq) && spare_holds_target_) {
    std::swap(model_.grid, spare_grid_);
    model_.max_squared_distance = max_sq;
    return;
  }
  spare_holds_target_ = !target_dirty_ && model_.grid;  // the grid about to be the spare is this target's
  model_.max_squared_distance = max_sq;
  TargetGrid memory = recycle(spare_grid_);
  spare_grid_ = std::move(model_.grid);
  if (!backend_->searchesGrid()) return;
  const int reach = spare_grid_ ? spare_grid_->reach : kDefaultReach;  // the last target's density, a first guess
  std::string why;  // the backend meets it again, falls back and reports it
  model_.grid = searchGridFor(target_->finite(), max_sq, reach, std::move(memory), why);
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
  while (reason_ == StopReason::NotConverged) {
    const Step step = iterate(final_, max_sq, clock);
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

IterativeClosestPoint::Step IterativeClosestPoint::iterate(const Eigen::Matrix4d& T, double max_sq, PhaseClock& clock) {
  if (settings_.method == Method::Gicp) {
    const Step step = gicpStep(T, max_sq);
    profile_.search_ms += clock.lap();
    return step;
  }
  if (settings_.method == Method::PointToPlane) {
    // Transform and associate on the backend; the linearised point-to-plane
    // system A^T A x = A^T b (PCL's LLS) from the correspondences; solve.
    const PlaneSystem system = planeStep(T, max_sq);
    profile_.search_ms += clock.lap();
    if (system.count < 3) return {system.count};
    conditioning_ = conditioningOf(system.AtA);
    const PlaneEstimate d = solvePointToPlane(system);
    return {system.count, d.transform, d.degenerate, system.meanSquaredDistance()};
  }
  // Transform, associate, accumulate: s = T p, t = NN(s), kept iff |t - s|^2 <= d_max^2;
  // then D = argmin sum |t - (R s + t0)|^2 (Umeyama).
  const Moments m = backend_->accumulate(T.cast<float>(), max_sq);
  profile_.search_ms += clock.lap();
  if (m.count < 3) return {m.count};
  const RigidEstimate d = estimateRigidTransform(m);
  return {m.count, d.transform, d.degenerate, m.meanSquaredDistance()};
}

PlaneSystem IterativeClosestPoint::planeStep(const Eigen::Matrix4d& T, double max_sq) {
  const Eigen::Matrix4f Tf = T.cast<float>();
  // |s| <= |t| + d for every correspondence: the bound that keeps the sums in range.
  PlaneScales k = PlaneScales::choose(target_->maxNorm() + std::min(std::sqrt(max_sq), 2 * target_->maxNorm() + 1e3),
                                      max_sq, source_->finite().size());
  k.huber = float(settings_.huber);
  Pass pass;
  pass.T = Tf;
  pass.max_squared_distance = max_sq;
  pass.cost = Method::PointToPlane;
  pass.plane = k;
  PassSums fused;
  if (backend_->accumulate(pass, fused)) return toPlaneSystem(fused.plane, k);
  // The host adapter: the backend's correspondences, the sums here.
  const Correspondences matches = backend_->correspondences(Tf, max_sq);
  const float* normals = target_normals_->at(matches, model_);
  const float* target = target_->finite().data();
  const PlaneSums sums = sumOverMatches<PlaneSums>(matches, source_->finite().data(), Tf, hostNormalOptions().threads,
                                                   [&](PlaneSums& part, const float* s, const Correspondence& c) {
                                                     addPlane(part, k, s, target + 4 * c.target_index,
                                                              normals + 4 * c.target_index, c.squared_distance);
                                                   });
  return toPlaneSystem(sums, k);
}

IterativeClosestPoint::Step IterativeClosestPoint::gicpStep(const Eigen::Matrix4d& T, double max_sq) {
  const Correspondences matches = backend_->correspondences(T.cast<float>(), max_sq);
  Step step{matches.size()};
  if (matches.size() < 3) return step;
  requireAt(*target_planes_, matches);
  Eigen::Matrix4d at = T;
  for (int k = 0; k < settings_.gicp.optimizer_iterations; ++k) {
    const GicpSystem system = gicpSystem(matches, at, max_sq);
    const GicpEstimate d = solveGicp(system);
    if (k == 0) {
      step.mse = system.meanSquaredDistance();
      conditioning_ = conditioningOf(system.H);
      step.degenerate = d.degenerate;
    }
    if (d.degenerate) break;
    at = d.transform * at;
    // The inner optimiser stops where a step is below the convergence test's thresholds.
    const double cosine = 0.5 * (d.transform.topLeftCorner<3, 3>().trace() - 1);
    if (d.transform.topRightCorner<3, 1>().squaredNorm() <= settings_.transformation_epsilon &&
        cosine >= rotationThreshold(settings_.rotation_epsilon, settings_.transformation_epsilon))
      break;
  }
  step.increment = at * T.inverse();
  return step;
}

GicpSystem IterativeClosestPoint::gicpSystem(const Correspondences& matches, const Eigen::Matrix4d& T,
                                             double max_sq) const {
  const Eigen::Matrix4f Tf = T.cast<float>();
  const Eigen::Matrix3d R = Tf.topLeftCorner<3, 3>().cast<double>();
  const double epsilon = settings_.gicp.epsilon;
  // |d| grows by the inner steps' motion: the bound allows for 1 m more than the search's.
  const double reach = std::sqrt(max_sq) + 1;
  const GicpScales k = GicpScales::choose(target_->maxNorm() + std::min(reach, 2 * target_->maxNorm() + 1e3),
                                          reach * reach, matches.size(), epsilon);
  const float* target = target_->finite().data();
  const GicpSums sums = sumOverMatches<GicpSums>(matches, source_->finite().data(), Tf, hostNormalOptions().threads,
                                                 [&](GicpSums& part, const float* s, const Correspondence& c) {
                                                   addGicp(part, k, R, s, target + 4 * c.target_index,
                                                           source_planes_.nxyz.data() + 4 * c.source_index,
                                                           target_planes_->normal(c.target_index), epsilon);
                                                 });
  return toGicpSystem(sums, k);
}

NormalOptions IterativeClosestPoint::hostNormalOptions() const {
  NormalOptions o = settings_.normals;
  if (o.threads == 0) o.threads = backend_threads_;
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
  const Moments m = backend_->accumulate(final_.cast<float>(), max_range);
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
  if (settings_.method == Method::PointToPlane) {
    const PlaneSystem p = planeStep(final_, max_sq);
    return covarianceOf(p.AtA, p.sum_squared_residual, p.count);
  }
  if (settings_.method == Method::Gicp) {
    const Correspondences matches = backend_->correspondences(final_.cast<float>(), max_sq);
    requireAt(*target_planes_, matches);
    const GicpSystem g = gicpSystem(matches, final_, max_sq);
    return sandwichCovarianceOf(g.H, g.gradient_spread, g.sum_weighted, 3 * g.count);
  }
  Correspondences c = backend_->correspondences(final_.cast<float>(), max_sq);
  std::sort(c.begin(), c.end(), [](const Correspondence& a, const Correspondence& b) {
    return a.source_index < b.source_index;  // one summation order whatever the backend's
  });
  const kernel::RowMajorTransform m = kernel::toRowMajor(Eigen::Matrix4f(final_.cast<float>()));
  std::vector<Eigen::Vector3d> moved;
  moved.reserve(c.size());
  double sum = 0;
  for (const Correspondence& x : c) {
    float s[3];
    kernel::fpps_move(m.data(), source_->finite().data() + 4 * x.source_index, s);  // as the backend moved it
    const float* t = target_->finite().data() + 4 * x.target_index;
    moved.emplace_back(s[0], s[1], s[2]);
    sum += (moved.back() - Eigen::Vector3d(t[0], t[1], t[2])).squaredNorm();
  }
  return covarianceOf(pointToPointInformation(moved), sum, 3 * c.size());
}

}  // namespace fpps
