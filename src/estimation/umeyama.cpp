#include <Eigen/LU>
#include <Eigen/SVD>
#include <stdexcept>

#include "fpps/estimation.h"

namespace fpps {

RigidEstimate estimateRigidTransform(const Moments& m) {
  if (m.count == 0) throw std::invalid_argument("fpps: cannot estimate a transform from no correspondences");
  const double n = double(m.count);
  const Eigen::Vector3d mu_s = m.sum_source / n, mu_t = m.sum_target / n;
  const Eigen::Matrix3d sigma = m.sum_target_source / n - mu_t * mu_s.transpose();

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) d(2) = -1;  // no reflections
  const Eigen::Matrix3d R = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();

  RigidEstimate e;
  e.singular_values = svd.singularValues();
  const double s0 = e.singular_values(0);
  e.degenerate = !(s0 > 0) || e.singular_values(1) <= 1e-12 * s0;
  e.transform.topLeftCorner<3, 3>() = R;
  // In absolute coordinates: t = (mu_t + o) - R (mu_s + o).
  e.transform.topRightCorner<3, 1>() = mu_t + m.origin - R * (mu_s + m.origin);
  return e;
}

}  // namespace fpps
