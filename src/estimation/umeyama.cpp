#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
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
  // Rank < 2 (a point or a line) leaves a rotation undetermined. "Zero" is
  // judged against the rounding noise of Sigma, not against s0: every backend
  // forms (t - o)(s - o)^T in float, each entry off by up to 2^-24 of
  // |t - o||s - o|, so coincident points give a noise matrix of full rank.
  // E|t - o||s - o| <= E[(t - o).(s - o)] + E|t - s|^2 / 2 (from 2ab <= a^2 + b^2).
  const double magnitude = m.sum_target_source.trace() / n + 0.5 * m.meanSquaredDistance();
  const double noise = std::ldexp(1.0, -20) * std::max(magnitude, 0.0);  // 16x the float bound
  const double s0 = e.singular_values(0);
  e.degenerate = !(s0 > noise) || e.singular_values(1) <= std::max(noise, 1e-12 * s0);
  e.transform.topLeftCorner<3, 3>() = R;
  // In absolute coordinates: t = (mu_t + o) - R (mu_s + o).
  e.transform.topRightCorner<3, 1>() = mu_t + m.origin - R * (mu_s + m.origin);
  return e;
}

}  // namespace fpps
