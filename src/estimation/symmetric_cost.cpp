// Symmetric point-to-plane (Rusinkiewicz, "A Symmetric Objective Function
// for ICP", SIGGRAPH 2019): both clouds' normals, n = n_s + n_t (the source
// normal turned by the current rotation, the pair oriented alike), and the
// rotation split half and half between them. Linearised (the paper's eq. 7):
//   min sum ((s - t).n + ((s + t) x n).a + n.t~)^2,
// a = axis tan(theta), t~ = t / cos(theta); the increment is
// R(theta) Tr(t~ cos(theta)) R(theta), a rotation by 2 theta in all. Its rows
// are point-to-plane's with s + t for s (and 2t for t, the same residual),
// so it sums in the same exact layout on the host from any backend's
// correspondences.
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "estimation/cost.h"
#include "estimation/host_sums.h"

namespace fpps {

namespace {

class SymmetricCost final : public Cost {
 public:
  FusedCost fusedPass() const override { return FusedCost::Moments; }
  void sourceChanged() override { source_normals_ = Normals(); }

  bool prepare(const CostInputs& in, TargetModel& model) override {
    const NormalOptions& o = in.settings.normals;
    if (o.radius != options_.radius || o.neighbors != options_.neighbors || o.min_neighbors != options_.min_neighbors)
      sourceChanged();
    options_ = o;
    if (source_normals_.nxyz.empty()) source_normals_ = estimateNormals(in.source.finite(), sourceOptions(o));
    if (in.target_normals.dirty()) in.target_normals.prepare(in.target, o, model);
    return false;
  }

  CostStep step(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq,
                const std::function<void()>& searched) override {
    const PlaneSystem system = sums(in, T, max_sq);
    searched();
    if (system.count < 3) return CostStep::tooFew(system.count);
    CostStep step{system.count, increment(system), isRankDeficient(system.AtA), system.meanSquaredDistance(),
                  conditioningOf(system.AtA)};
    return step;
  }

  EstimateCovariance covariance(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq) override {
    const PlaneSystem p = sums(in, T, max_sq);
    return covarianceOf(p.AtA, p.sum_squared_residual, p.count);
  }

 private:
  // The sums over the backend's correspondences at T.
  PlaneSystem sums(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq) {
    const Eigen::Matrix4f Tf = T.cast<float>();
    const Eigen::Matrix3f R = Tf.topLeftCorner<3, 3>();
    // |s + t| <= 2 |t| + d: twice point-to-plane's bound.
    const double reach = std::min(std::sqrt(max_sq), 2 * in.target.maxNorm() + 1e3);
    const PlaneScales k = PlaneScales::choose(2 * (in.target.maxNorm() + reach), max_sq, in.source.finite().size());
    const Correspondences matches = in.backend.correspondences(Tf, max_sq);
    const float* target_normals = in.target_normals.at(matches, in.model);
    const float* target = in.target.finite().data();
    const PlaneSums s = sumOverMatches<PlaneSums>(
        matches, in.source.finite().data(), Tf, in.threads(),
        [&](PlaneSums& part, const float* p, const Correspondence& c) {
          const float* t = target + 4 * c.target_index;
          const Eigen::Vector3f n =
              pairNormal(R, source_normals_.nxyz.data() + 4 * c.source_index, target_normals + 4 * c.target_index);
          const float sum[3] = {p[0] + t[0], p[1] + t[1], p[2] + t[2]}, twice[3] = {2 * t[0], 2 * t[1], 2 * t[2]};
          addPlane(part, k, sum, twice, n.data(), c.squared_distance);
        });
    return toPlaneSystem(s, k);
  }

  // A source is often a sample, far sparser than the target its radius is
  // for: its normals from its k nearest points, as many as it takes.
  static NormalOptions sourceOptions(NormalOptions o) {
    if (o.neighbors == 0) o.neighbors = kSourceNeighbors;
    return o;
  }
  static constexpr int kSourceNeighbors = 10;

  // n_s turned by R plus n_t, oriented as n_t, unit; one alone where the
  // other point has none, zero where neither has (the row adds nothing).
  static Eigen::Vector3f pairNormal(const Eigen::Matrix3f& R, const float* source, const float* target) {
    const Eigen::Vector3f ns =
        source[3] > 0 ? Eigen::Vector3f(R * Eigen::Vector3f(source[0], source[1], source[2])) : Eigen::Vector3f::Zero();
    const Eigen::Vector3f nt =
        target[3] > 0 ? Eigen::Vector3f(target[0], target[1], target[2]) : Eigen::Vector3f::Zero();
    const Eigen::Vector3f n = ns.dot(nt) < 0 ? Eigen::Vector3f(nt - ns) : Eigen::Vector3f(nt + ns);
    const float norm = n.norm();
    return norm > 0 ? Eigen::Vector3f(n / norm) : n;
  }

  // R(theta) Tr(t~ cos(theta)) R(theta) from x = (a, t~).
  static Eigen::Matrix4d increment(const PlaneSystem& p) {
    const Eigen::Matrix<double, 6, 1> x = p.AtA.ldlt().solve(p.Atb);
    const Eigen::Vector3d a = x.head<3>();
    const double theta = std::atan(a.norm());
    Eigen::Matrix4d half = Eigen::Matrix4d::Identity(), shift = Eigen::Matrix4d::Identity();
    if (theta > 0) half.topLeftCorner<3, 3>() = Eigen::AngleAxisd(theta, a.normalized()).toRotationMatrix();
    shift.topRightCorner<3, 1>() = x.tail<3>() * std::cos(theta);
    return half * shift * half;
  }

  NormalOptions options_{-1};  // those the source's normals were estimated with
  Normals source_normals_;
};

}  // namespace

std::unique_ptr<Cost> makeSymmetricCost() {
  return std::make_unique<SymmetricCost>();
}

}  // namespace fpps
