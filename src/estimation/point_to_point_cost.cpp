// Point-to-point (the paper's and PCL's IterativeClosestPoint): transform,
// associate, accumulate on the backend, s = T p, t = NN(s), kept iff
// |t - s|^2 <= d_max^2; then D = argmin sum |t - (R s + t0)|^2 (Umeyama).
#include <algorithm>
#include <vector>

#include "cloud/kernel_math.h"
#include "estimation/cost.h"
#include "fpps/estimation.h"

namespace fpps {

namespace {

class PointToPointCost final : public Cost {
 public:
  FusedCost fusedPass() const override { return FusedCost::Moments; }
  bool prepare(const CostInputs&, TargetModel&) override { return false; }

  CostStep step(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq,
                const std::function<void()>& searched) override {
    const Moments m = in.backend.moments(T.cast<float>(), max_sq);
    searched();
    if (m.count < 3) return CostStep::tooFew(m.count);
    const RigidEstimate d = estimateRigidTransform(m);
    return {m.count, d.transform, d.degenerate, m.meanSquaredDistance(), std::nullopt};
  }

  EstimateCovariance covariance(const CostInputs& in, const Eigen::Matrix4d& T, double max_sq) override {
    Correspondences c = in.backend.correspondences(T.cast<float>(), max_sq);
    std::sort(c.begin(), c.end(), [](const Correspondence& a, const Correspondence& b) {
      return a.source_index < b.source_index;  // one summation order whatever the backend's
    });
    const kernel::RowMajorTransform m = kernel::toRowMajor(Eigen::Matrix4f(T.cast<float>()));
    std::vector<Eigen::Vector3d> moved;
    moved.reserve(c.size());
    double sum = 0;
    for (const Correspondence& x : c) {
      float s[3];
      kernel::fpps_move(m.data(), in.source.finite().data() + 4 * x.source_index, s);  // as the backend moved it
      const float* t = in.target.finite().data() + 4 * x.target_index;
      moved.emplace_back(s[0], s[1], s[2]);
      sum += (moved.back() - Eigen::Vector3d(t[0], t[1], t[2])).squaredNorm();
    }
    return covarianceOf(pointToPointInformation(moved), sum, 3 * c.size());
  }
};

}  // namespace

std::unique_ptr<Cost> makePointToPointCost() {
  return std::make_unique<PointToPointCost>();
}

}  // namespace fpps
