#pragma once
// Point-to-point transformation estimation from accumulated moments: the
// closed-form least-squares rigid motion of Umeyama (1991) without scaling,
// as PCL's TransformationEstimationSVD computes it.
#include <Eigen/Core>

#include "fpps/moments.h"

namespace fpps {

struct RigidEstimate {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();  // of the cross-covariance, descending
  // The correspondences do not determine a rotation: they are (nearly)
  // collinear or coincident, so the covariance has rank < 2.
  bool degenerate = false;
};

// Minimises sum |t_i - (R s_i + t)|^2 over the correspondences in `m`:
//   mu_s = sum s / N, mu_t = sum t / N, Sigma = sum t s^T / N - mu_t mu_s^T = U S V^T,
//   R = U diag(1, 1, det(U) det(V)) V^T, t = mu_t - R mu_s.
// Needs m.count >= 1.
RigidEstimate estimateRigidTransform(const Moments& m);

}  // namespace fpps
