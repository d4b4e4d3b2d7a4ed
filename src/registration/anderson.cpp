#include "registration/anderson.h"

#include <Eigen/Geometry>
#include <Eigen/QR>

namespace fpps {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

Vector6d toParameters(const Eigen::Matrix4d& T) {
  const Eigen::AngleAxisd r(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  Vector6d p;
  p << r.angle() * r.axis(), T.topRightCorner<3, 1>();
  return p;
}

Eigen::Matrix4d fromParameters(const Vector6d& p) {
  const Eigen::Vector3d w = p.head<3>();
  const double angle = w.norm();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (angle > 0) T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  T.topRightCorner<3, 1>() = p.tail<3>();
  return T;
}

}  // namespace

Eigen::Matrix4d AndersonAcceleration::next(const Eigen::Matrix4d& x, const Eigen::Matrix4d& g) {
  const Vector6d gv = toParameters(g), f = gv - toParameters(x);
  if (have_last_) {
    if (dg_.cols() != m_) dg_.resize(6, m_), df_.resize(6, m_);
    int column = count_;  // the order of columns does not matter
    if (count_ < m_)
      ++count_;
    else
      column = oldest_, oldest_ = (oldest_ + 1) % m_;
    dg_.col(column) = gv - last_g_;
    df_.col(column) = f - last_f_;
  }
  last_g_ = gv, last_f_ = f, have_last_ = true;
  if (count_ == 0) return g;
  const Eigen::VectorXd theta = df_.leftCols(count_).colPivHouseholderQr().solve(f);
  const Vector6d extrapolated = gv - dg_.leftCols(count_) * theta;
  if (!extrapolated.allFinite()) {
    reset();
    return g;
  }
  return fromParameters(extrapolated);
}

}  // namespace fpps
