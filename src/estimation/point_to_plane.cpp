#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "backend/kernel_math.h"
#include "fpps/plane_system.h"

namespace fpps {
PlaneScales PlaneScales::choose(double magnitude, double max_squared, std::size_t n) {
  const double S = std::max(magnitude, 1.0), D2 = std::min(max_squared, 4 * S * S);
  PlaneScales k;
  k.quadratic = fixedPointScale(S * S, n);
  k.linear = fixedPointScale(S * std::sqrt(D2), n);
  k.squared = fixedPointScale(D2, n);
  return k;
}

void addPlane(PlaneSums& sums, const PlaneScales& k, const float* s, const float* t, const float* n, float d2) {
  const float scales[4] = {k.quadratic, k.linear, k.squared, k.huber};
  kernel::fpps_add_plane(sums.data(), s, t, n, d2, scales);
}

PlaneSystem toPlaneSystem(const PlaneSums& sums, const PlaneScales& k) {
  PlaneSystem p;
  p.count = std::uint64_t(sums[0]);
  int slot = 1;
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) p.AtA(r, q) = p.AtA(q, r) = double(sums[std::size_t(slot++)]) / k.quadratic;
  for (int r = 0; r < 6; ++r) p.Atb(r) = double(sums[std::size_t(22 + r)]) / k.linear;
  p.sum_squared_distance = double(sums[28]) / k.squared;
  p.sum_squared_residual = double(sums[29]) / k.squared;
  return p;
}

bool isRankDeficient(const Eigen::Matrix<double, 6, 6>& AtA) {
  // Rotation rows carry a lever arm (metres) that translation rows do not, so
  // the columns are scaled to a unit diagonal first; each entry of the scaled
  // matrix is then off by about 2^-24 (float products), and a direction with
  // an eigenvalue within a small multiple of that is unconstrained.
  const Eigen::Matrix<double, 6, 1> d = AtA.diagonal();
  if (!(d.minCoeff() > 0) || !d.allFinite()) return true;
  const Eigen::Matrix<double, 6, 1> w = d.cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, 6, 6> N = w.asDiagonal() * AtA * w.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(N, Eigen::EigenvaluesOnly);
  return !(eig.eigenvalues()(0) > std::ldexp(1.0, -16));
}

PlaneEstimate solvePointToPlane(const PlaneSystem& p) {
  PlaneEstimate e;
  e.degenerate = isRankDeficient(p.AtA);
  const Eigen::Matrix<double, 6, 1> x = p.AtA.ldlt().solve(p.Atb);
  const double ca = std::cos(x(0)), sa = std::sin(x(0)), cb = std::cos(x(1)), sb = std::sin(x(1));
  const double cg = std::cos(x(2)), sg = std::sin(x(2));
  Eigen::Matrix4d& T = e.transform;
  T << cg * cb, -sg * ca + cg * sb * sa, sg * sa + cg * sb * ca, x(3),  //
      sg * cb, cg * ca + sg * sb * sa, -cg * sa + sg * sb * ca, x(4),   //
      -sb, cb * sa, cb * ca, x(5),                                      //
      0, 0, 0, 1;
  return e;
}

}  // namespace fpps
