#pragma once
// Point-to-plane ICP's per-iteration linear system, accumulated exactly (as
// the point-to-point moments) and solved as PCL's
// TransformationEstimationPointToPlaneLLS solves it.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "fpps/fixed_point_moments.h"

namespace fpps {

using PlaneSums = std::array<std::int64_t, 30>;  // layout: fpps_add_plane in kernels/cl/fpps_moments.h

struct PlaneScales {
  float quadratic = 1, linear = 1, squared = 1;  // powers of two for j j^T, j d, and squared distances
  float huber = 0;  // robust threshold on point-to-plane residuals (m): beyond it a row weighs huber / |d|; 0: none
  // Bounds: |s| <= magnitude (absolute coordinates, as PCL linearises about the
  // origin), d^2 <= max_squared, at most n correspondences.
  static PlaneScales choose(double magnitude, double max_squared, std::size_t n);
};

struct PlaneSystem {
  std::uint64_t count = 0;  // correspondences (with or without a normal)
  Eigen::Matrix<double, 6, 6> AtA = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> Atb = Eigen::Matrix<double, 6, 1>::Zero();
  double sum_squared_distance = 0;  // point-to-point, for PCL's MSE tests
  double sum_squared_residual = 0;  // point-to-plane
  double meanSquaredDistance() const { return count ? sum_squared_distance / double(count) : 0.0; }
};

void addPlane(PlaneSums& sums, const PlaneScales& k, const float* s, const float* t, const float* n, float d2);
PlaneSystem toPlaneSystem(const PlaneSums& sums, const PlaneScales& k);

struct PlaneEstimate {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  // A^T A is (nearly) singular: a single plane, say, along which motion is
  // unobservable. The transform is then not to be trusted.
  bool degenerate = false;
};

// Some motion is unobservable: A^T A has an eigenvalue within float noise of
// zero after scaling its columns to a unit diagonal (a plane, a line, a point).
bool isRankDeficient(const Eigen::Matrix<double, 6, 6>& AtA);

// How well A^T A fixes each motion. ratio: its least eigenvalue over its
// greatest, rotations in metres at the points' typical lever arm (L^2 = the
// rotation rows' trace over the translation rows'); weakest: the parameter
// that dominates that least fixed direction (0-2 rotation about x y z, 3-5
// translation along x y z). weakest_translation: the least fixed direction of
// translation with rotation left free (the Schur complement of the rotation
// block). A corridor of bare walls scores far below streets (docs/odometry.md, "Other
// sensors and places").
struct Conditioning {
  double ratio = std::numeric_limits<double>::quiet_NaN();  // NaN: not measured (point-to-point)
  int weakest = -1;
  Eigen::Vector3d weakest_translation = Eigen::Vector3d::Zero();  // unit, in the target's frame
  std::string weakestName() const;                                // "rotation about x", ...
  std::string weakestTranslationName() const;                     // "translation along x", ...
};
Conditioning conditioningOf(const Eigen::Matrix<double, 6, 6>& AtA);

// x = (A^T A)^-1 A^T b = (alpha, beta, gamma, tx, ty, tz), R = Rz(gamma) Ry(beta) Rx(alpha).
PlaneEstimate solvePointToPlane(const PlaneSystem& system);

}  // namespace fpps
