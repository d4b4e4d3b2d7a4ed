#include "fpps/covariance.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace fpps {

namespace {
// The inverse through the eigenvalues: a direction with none (a corridor's
// axis for point-to-plane) makes it infinite (false), not a huge noise.
bool inverseOf(const Eigen::Matrix<double, 6, 6>& H, Eigen::Matrix<double, 6, 6>& inverse) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(H);
  const double floor = eig.eigenvalues().maxCoeff() * 1e-15;
  Eigen::Matrix<double, 6, 1> d;
  for (int i = 0; i < 6; ++i)
    d(i) = eig.eigenvalues()(i) > floor ? 1.0 / eig.eigenvalues()(i) : std::numeric_limits<double>::infinity();
  if (!d.allFinite()) return false;
  inverse = eig.eigenvectors() * d.asDiagonal() * eig.eigenvectors().transpose();
  return true;
}

EstimateCovariance fromInverse(const Eigen::Matrix<double, 6, 6>& H, double sum_squared_residuals,
                               std::size_t residuals, const Eigen::Matrix<double, 6, 6>* spread) {
  EstimateCovariance c;
  c.residuals = residuals;
  if (residuals <= 6 || !H.allFinite() || !std::isfinite(sum_squared_residuals)) return c;
  c.residual_variance = sum_squared_residuals / double(residuals - 6);
  Eigen::Matrix<double, 6, 6> inverse;
  if (!inverseOf(H, inverse)) {
    c.matrix.setConstant(std::numeric_limits<double>::infinity());
  } else {
    const Eigen::Matrix<double, 6, 6> C =
        spread ? Eigen::Matrix<double, 6, 6>(inverse * *spread * inverse) : c.residual_variance * inverse;
    c.matrix = 0.5 * (C + C.transpose());  // symmetric to the last bit: its rows and columns read alike
  }
  c.valid = true;
  return c;
}
}  // namespace

EstimateCovariance covarianceOf(const Eigen::Matrix<double, 6, 6>& JtJ, double sum_squared_residuals,
                                std::size_t residuals) {
  return fromInverse(JtJ, sum_squared_residuals, residuals, nullptr);
}

EstimateCovariance sandwichCovarianceOf(const Eigen::Matrix<double, 6, 6>& H,
                                        const Eigen::Matrix<double, 6, 6>& gradient_spread,
                                        double sum_weighted_residuals, std::size_t residuals) {
  if (!gradient_spread.allFinite()) return EstimateCovariance{};
  return fromInverse(H, sum_weighted_residuals, residuals, &gradient_spread);
}

Eigen::Matrix<double, 6, 6> pointToPointInformation(const std::vector<Eigen::Vector3d>& moved_source) {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  for (const Eigen::Vector3d& s : moved_source) {
    Eigen::Matrix<double, 3, 6> J;
    J.leftCols<3>() << 0, s.z(), -s.y(), -s.z(), 0, s.x(), s.y(), -s.x(), 0;  // -[s]x
    J.rightCols<3>().setIdentity();
    H.noalias() += J.transpose() * J;
  }
  return H;
}

Eigen::Vector3d EstimateCovariance::rotationStd() const {
  return matrix.diagonal().head<3>().cwiseSqrt();
}

Eigen::Vector3d EstimateCovariance::translationStd() const {
  return matrix.diagonal().tail<3>().cwiseSqrt();
}

Eigen::Vector3d EstimateCovariance::weakestTranslation() const {
  if (!matrix.allFinite()) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(matrix.bottomRightCorner<3, 3>());
  return eig.eigenvectors().col(2);
}

double EstimateCovariance::weakestTranslationStd() const {
  if (!matrix.allFinite()) return std::numeric_limits<double>::infinity();
  return std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(matrix.bottomRightCorner<3, 3>()).eigenvalues()(2));
}

}  // namespace fpps
