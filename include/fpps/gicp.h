#pragma once
// Generalized-ICP's cost (Segal et al. 2009, plane-to-plane): minimise
// sum_i d_i^T M_i d_i over the correspondences, d = t - s for the moved source
// point s and its nearest target point t, M = (C_t + R C_s R^T)^-1 with each
// point's covariance C from its neighbours (GicpOptions below) and
// R the current rotation. One Gauss-Newton step solves H x = b for the left
// increment x = (rotation, translation), J = [-[s]x, I]:
//   H = sum J^T M J,  b = sum J^T M d.
// The sums are exact (fixed point, as the other costs'), so any order and any
// thread count give the same bits, and so does every backend.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "fpps/normals.h"
#include "fpps/point_cloud.h"

namespace fpps {

// Generalized-ICP: each point's covariance from its k nearest points (the
// point included), regularised as Segal et al. (its eigenvalues replaced by
// 1, 1, epsilon: C = I - (1 - epsilon) n n^T about its normal n; identity
// where the neighbours span no plane), residuals weighted by
// (C_t + R C_s R^T)^-1.
// The neighbourhoods a covariance may come from (the setter's and the CLI's bounds).
constexpr int kMinGicpNeighbors = 3, kMaxGicpNeighbors = 1000;

struct GicpOptions {
  int neighbors = 20;            // PCL's correspondence randomness, fast_gicp's and small_gicp's k
  double epsilon = 1e-3;         // PCL's gicp_epsilon
  int optimizer_iterations = 1;  // Gauss-Newton steps per correspondence search (PCL's inner optimiser: 20)
};

// Each point's plane from its k nearest points (the point included, fpps's
// exact k-nearest search): the normal of their covariance's smallest eigenvalue (w = 1), or
// none (w = 0) where they span no plane.
Normals gicpPlanes(const PointCloud& cloud, const GicpOptions& options, int threads = 0);
// The normal estimation that gives them (for a NormalField: planes on demand).
NormalOptions gicpPlaneOptions(const GicpOptions& options, int threads = 0);

// The regularised covariance I - (1 - epsilon) n n^T of a point with plane n
// (x y z w), the identity where it has none.
Eigen::Matrix3d gicpCovariance(const float* plane, double epsilon);

// count, H's upper triangle by rows (21), b (6), sum |d|^2, sum d^T M d, and
// the upper triangle of sum g g^T (21) over the terms g = J^T M d.
using GicpSums = std::array<std::int64_t, 51>;

struct GicpScales {
  float quadratic = 1, linear = 1, squared = 1, weighted = 1;  // powers of two for H, b, |d|^2, d^T M d
  float spread = 1;                                            // for g g^T
  // Bounds: |s| <= magnitude, |d|^2 <= max_squared, at most n correspondences,
  // |M| <= 1 / (2 epsilon).
  static GicpScales choose(double magnitude, double max_squared, std::size_t n, double epsilon);
};

struct GicpSystem {
  std::uint64_t count = 0;
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  double sum_squared_distance = 0;  // point-to-point, for PCL's MSE tests
  double sum_weighted = 0;          // the cost, sum d^T M d
  // sum g g^T: how the terms of b spread, for the covariance H^-1 (sum g g^T) H^-1.
  Eigen::Matrix<double, 6, 6> gradient_spread = Eigen::Matrix<double, 6, 6>::Zero();
  double meanSquaredDistance() const { return count ? sum_squared_distance / double(count) : 0.0; }
};

// One correspondence's terms: s moved, t its match, their planes, R the
// rotation that moved s. `spread`: also sum g g^T (only the covariance reads
// it; the optimiser's steps leave it zero).
void addGicp(GicpSums& sums, const GicpScales& k, const Eigen::Matrix3d& R, const float* s, const float* t,
             const float* source_plane, const float* target_plane, double epsilon, bool spread = true);
GicpSystem toGicpSystem(const GicpSums& sums, const GicpScales& k);

struct GicpEstimate {
  Eigen::Matrix4d transform =
      Eigen::Matrix4d::Identity();  // exp(x): rotation by angle-axis x.head<3>(), then x.tail<3>()
  bool degenerate = false;          // H (nearly) singular: some motion unobserved
};
GicpEstimate solveGicp(const GicpSystem& system);

}  // namespace fpps
