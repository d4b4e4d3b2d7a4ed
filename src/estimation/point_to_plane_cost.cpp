// Point-to-plane (PCL's IterativeClosestPointWithNormals with
// TransformationEstimationPointToPlaneLLS): the linearised system
// A^T A x = A^T b over the correspondences and the target's normals, fused
// on a backend that can (opencl's grid), else summed by the host adapter.
#include <algorithm>
#include <cmath>

#include "estimation/cost.h"
#include "estimation/host_sums.h"

namespace fpps {

namespace {

class PointToPlaneCost final : public Cost {
 public:
  FusedCost fusedPass() const override { return FusedCost::PointToPlane; }

  bool prepare(const CostInputs& in, TargetModel& model) override {
    if (!in.target_normals.dirty()) return false;
    in.target_normals.prepare(in.target, in.settings.normals, model);
    return true;
  }

  CostStep step(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq,
                const std::function<void()>& searched) override {
    const PlaneSystem system = sums(in, T, max_sq);
    searched();
    if (system.count < 3) return CostStep::tooFew(system.count);
    const PlaneEstimate d = solvePointToPlane(system);
    return {system.count, d.transform, d.degenerate, system.meanSquaredDistance(), conditioningOf(system.AtA)};
  }

  EstimateCovariance covariance(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq) override {
    const PlaneSystem p = sums(in, T, max_sq);
    return covarianceOf(p.AtA, p.sum_squared_residual, p.count);
  }

 private:
  static PlaneSystem sums(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq) {
    const Eigen::Matrix4f Tf = T.cast<float>();
    // |s| <= |t| + d for every correspondence: the bound that keeps the sums in range.
    const double reach = std::min(std::sqrt(max_sq), 2 * in.target.maxNorm() + 1e3);
    PlaneScales k = PlaneScales::choose(in.target.maxNorm() + reach, max_sq, in.source.finite().size());
    k.huber = float(in.settings.huber);
    Pass pass;
    pass.T = Tf;
    pass.max_squared_distance = max_sq;
    pass.cost = FusedCost::PointToPlane;
    pass.plane = k;
    PassSums fused;
    if (in.backend.accumulate(pass, fused)) return toPlaneSystem(fused.plane, k);
    // The host adapter: the backend's correspondences, the sums here.
    const Correspondences matches = in.backend.correspondences(Tf, max_sq);
    const float* normals = in.target_normals.at(matches, in.model);
    const float* target = in.target.finite().data();
    const PlaneSums s = sumOverMatches<PlaneSums>(matches, in.source.finite().data(), Tf, in.threads(),
                                                  [&](PlaneSums& part, const float* p, const Correspondence& c) {
                                                    addPlane(part, k, p, target + 4 * c.target_index,
                                                             normals + 4 * c.target_index, c.squared_distance);
                                                  });
    return toPlaneSystem(s, k);
  }
};

}  // namespace

std::unique_ptr<Cost> makePointToPlaneCost() {
  return std::make_unique<PointToPlaneCost>();
}

}  // namespace fpps
