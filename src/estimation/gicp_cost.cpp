// Generalized-ICP (gicp.h): the backend's correspondences at T, then up to
// optimizer_iterations Gauss-Newton steps on them, each point weighted by
// both clouds' covariances, computed once per cloud whatever the backend.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>

#include "estimation/cost.h"
#include "estimation/host_sums.h"

namespace fpps {

namespace {

class GicpCost final : public Cost {
 public:
  FusedCost fusedPass() const override { return FusedCost::Moments; }
  void sourceChanged() override { source_planes_ = Normals(); }
  void targetChanged() override { target_planes_.reset(); }

  bool prepare(const CostInputs& in, TargetModel&) override {
    if (in.settings.gicp.neighbors != neighbors_) {  // covariances of other neighbourhoods
      sourceChanged();
      targetChanged();
      neighbors_ = in.settings.gicp.neighbors;
    }
    if (!target_planes_)
      target_planes_ =
          std::make_unique<NormalField>(in.target.finite(), gicpPlaneOptions(in.settings.gicp, in.threads()));
    if (source_planes_.nxyz.empty()) source_planes_ = gicpPlanes(in.source.finite(), in.settings.gicp, in.threads());
    return false;
  }

  CostStep step(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq,
                const std::function<void()>& searched) override {
    const Correspondences matches = in.backend.correspondences(T.cast<float>(), max_sq);
    CostStep step = CostStep::tooFew(matches.size());
    if (matches.size() >= 3) optimise(in, matches, T, max_sq, step);
    searched();
    return step;
  }

  EstimateCovariance covariance(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq) override {
    const Correspondences matches = in.backend.correspondences(T.cast<float>(), max_sq);
    requireAt(*target_planes_, matches);
    const GicpSystem g = system(in, matches, T, max_sq, true);
    return sandwichCovarianceOf(g.H, g.gradient_spread, g.sum_weighted, 3 * g.count);
  }

 private:
  void optimise(const CostInputs& in, const Correspondences& matches, const Eigen::Matrix4d& T, double max_sq,
                CostStep& step) {
    requireAt(*target_planes_, matches);
    Eigen::Matrix4d at = T;
    for (int k = 0; k < in.settings.gicp.optimizer_iterations; ++k) {
      const GicpSystem s = system(in, matches, at, max_sq, false);
      const GicpEstimate d = solveGicp(s);
      if (k == 0) {
        step.mse = s.meanSquaredDistance();
        step.conditioning = conditioningOf(s.H);
        step.degenerate = d.degenerate;
      }
      if (d.degenerate) break;
      at = d.transform * at;
      // The inner optimiser stops where a step is below the convergence test's thresholds.
      const double cosine = 0.5 * (d.transform.topLeftCorner<3, 3>().trace() - 1);
      if (d.transform.topRightCorner<3, 1>().squaredNorm() <= in.settings.step_translation &&
          cosine >= in.settings.step_cosine)
        break;
    }
    step.increment = at * T.inverse();
  }

  // The GICP system of `matches` with the source moved by T (`spread`: with
  // sum g g^T, for the covariance).
  GicpSystem system(const CostInputs& in, const Correspondences& matches, const Eigen::Matrix4d& T, double max_sq,
                    bool spread) const {
    const Eigen::Matrix4f Tf = T.cast<float>();
    const Eigen::Matrix3d R = Tf.topLeftCorner<3, 3>().cast<double>();
    const double epsilon = in.settings.gicp.epsilon;
    // |d| grows by the inner steps' motion: the bound allows for 1 m more than the search's.
    const double reach = std::sqrt(max_sq) + 1;
    const double magnitude = in.target.maxNorm() + std::min(reach, 2 * in.target.maxNorm() + 1e3);
    const GicpScales k = GicpScales::choose(magnitude, reach * reach, matches.size(), epsilon);
    const float* target = in.target.finite().data();
    const GicpSums sums = sumOverMatches<GicpSums>(matches, in.source.finite().data(), Tf, in.threads(),
                                                   [&](GicpSums& part, const float* s, const Correspondence& c) {
                                                     addGicp(part, k, R, s, target + 4 * c.target_index,
                                                             source_planes_.nxyz.data() + 4 * c.source_index,
                                                             target_planes_->normal(c.target_index), epsilon, spread);
                                                   });
    return toGicpSystem(sums, k);
  }

  int neighbors_ = -1;  // the neighbourhood the planes below were computed with
  // Each source point's plane (empty: to compute), the target's on demand
  // (only where a correspondence needs one; null: to start).
  Normals source_planes_;
  std::unique_ptr<NormalField> target_planes_;
};

}  // namespace

std::unique_ptr<Cost> makeGicpCost() {
  return std::make_unique<GicpCost>();
}

}  // namespace fpps
