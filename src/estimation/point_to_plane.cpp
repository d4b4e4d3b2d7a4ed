#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "cloud/kernel_math.h"
#include "estimation/system_slots.h"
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

static_assert(std::tuple_size<PlaneSums>::value == FPPS_PLANE_SLOTS, "PlaneSums is fpps_add_plane's layout");

PlaneSystem toPlaneSystem(const PlaneSums& sums, const PlaneScales& k) {
  PlaneSystem p;
  p.count = std::uint64_t(sums[FPPS_SLOT_COUNT]);
  p.AtA = readTriangle(sums.data() + FPPS_SLOT_MATRIX, k.quadratic);
  p.Atb = readVector(sums.data() + FPPS_SLOT_VECTOR, k.linear);
  p.sum_squared_distance = double(sums[FPPS_SLOT_SCALARS]) / k.squared;
  p.sum_squared_residual = double(sums[FPPS_SLOT_SCALARS + 1]) / k.squared;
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

Conditioning conditioningOf(const Eigen::Matrix<double, 6, 6>& AtA) {
  Conditioning c;
  const double rotation = AtA.diagonal().head<3>().sum(), translation = AtA.diagonal().tail<3>().sum();
  const Eigen::LDLT<Eigen::Matrix3d> rr(AtA.topLeftCorner<3, 3>());
  if (!(rotation > 0) || !(translation > 0) || !AtA.allFinite() || rr.info() != Eigen::Success) return {0.0, -1, {}};
  Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Ones();
  d.head<3>().setConstant(std::sqrt(translation / rotation));  // 1 / L
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(d.asDiagonal() * AtA * d.asDiagonal());
  c.ratio = std::max(eig.eigenvalues()(0), 0.0) / eig.eigenvalues()(5);
  eig.eigenvectors().col(0).cwiseAbs().maxCoeff(&c.weakest);
  const Eigen::Matrix3d tr = AtA.bottomLeftCorner<3, 3>();
  const Eigen::Matrix3d schur = AtA.bottomRightCorner<3, 3>() - tr * rr.solve(tr.transpose());
  c.weakest_translation = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(schur).eigenvectors().col(0);
  return c;
}

std::string Conditioning::weakestName() const {
  static const char* const kNames[6] = {"rotation about x",    "rotation about y",    "rotation about z",
                                        "translation along x", "translation along y", "translation along z"};
  return weakest >= 0 && weakest < 6 ? kNames[weakest] : "unknown";
}

std::string Conditioning::weakestTranslationName() const {
  const Eigen::Vector3d a = weakest_translation.cwiseAbs();
  int axis = 0;
  if (!(a.maxCoeff(&axis) > 0)) return "unknown";
  if (a(axis) > 0.9) return std::string("translation along ") + "xyz"[axis];
  std::ostringstream s;
  s.precision(2);
  s << "translation along (" << weakest_translation.x() << ", " << weakest_translation.y() << ", "
    << weakest_translation.z() << ")";
  return s.str();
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
