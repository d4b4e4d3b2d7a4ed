#pragma once
// What an estimate is worth: the covariance of its six motion parameters
// from the cost's own Gauss-Newton system at the solution, scaled by the
// residuals' variance: C = s^2 (J^T J)^-1, s^2 = sum r^2 / (m - 6) over the m
// residuals (three a correspondence for point-to-point, one for
// point-to-plane). The parameters are a small motion applied on the left of
// the estimate (T = exp(d) T_hat, as each ICP increment is), d = (rotation
// about x, y, z in rad; translation along x, y, z in m), in the target's frame.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace fpps {

struct EstimateCovariance {
  Eigen::Matrix<double, 6, 6> matrix = Eigen::Matrix<double, 6, 6>::Zero();
  double residual_variance = 0;            // s^2 (m^2)
  std::size_t residuals = 0;               // m
  bool valid = false;                      // false: no solution, or 6 residuals or fewer
  Eigen::Vector3d rotationStd() const;     // rad, about x, y, z
  Eigen::Vector3d translationStd() const;  // m, along x, y, z
  // The translation the estimate fixes least (a unit vector: the largest
  // eigenvector of the translation block) and its standard deviation (m).
  Eigen::Vector3d weakestTranslation() const;
  double weakestTranslationStd() const;
};

// From J^T J (6x6, rows as above) and the sum of squared residuals over m
// residuals. A direction J^T J does not fix at all gets an infinite variance.
EstimateCovariance covarianceOf(const Eigen::Matrix<double, 6, 6>& JtJ, double sum_squared_residuals,
                                std::size_t residuals);

// A weighted cost whose weights model the noise only roughly (GICP's
// regularised covariances): the sandwich H^-1 S H^-1 from its Gauss-Newton
// matrix H and the spread S = sum g g^T of each residual's gradient terms
// g = J^T W r, right whatever the weights' scale and shape (a residual along
// the normals alone gets one third of s^2 H^-1's variance wrong, sqrt(3) in
// sigma). residual_variance: sum r^T W r / (m - 6), as a measure of fit.
EstimateCovariance sandwichCovarianceOf(const Eigen::Matrix<double, 6, 6>& H,
                                        const Eigen::Matrix<double, 6, 6>& gradient_spread,
                                        double sum_weighted_residuals, std::size_t residuals);

// Point-to-point's J^T J over the moved source points s of the
// correspondences: J = [-[s]x, I] per point (three residuals each).
Eigen::Matrix<double, 6, 6> pointToPointInformation(const std::vector<Eigen::Vector3d>& moved_source);

}  // namespace fpps
