#include "fpps/gicp.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#if defined(__x86_64__)
#include <emmintrin.h>
#endif

#include "estimation/system_slots.h"
#include "fpps/fixed_point_moments.h"
#include "fpps/plane_system.h"

namespace fpps {

NormalOptions gicpPlaneOptions(const GicpOptions& o, int threads) {
  NormalOptions n;
  n.neighbors = o.neighbors;
  n.min_neighbors = 3;
  n.threads = threads;
  return n;  // the sign toward the viewpoint does not matter: n n^T
}

Normals gicpPlanes(const PointCloud& cloud, const GicpOptions& o, int threads) {
  return estimateNormals(cloud, gicpPlaneOptions(o, threads));
}

Eigen::Matrix3d gicpCovariance(const float* plane, double epsilon) {
  if (!(plane[3] > 0)) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d n(plane[0], plane[1], plane[2]);
  return Eigen::Matrix3d::Identity() - (1 - epsilon) * n * n.transpose();
}

GicpScales GicpScales::choose(double magnitude, double max_squared, std::size_t n, double epsilon) {
  const double S = std::max(magnitude, 1.0) + 1, D2 = std::min(max_squared, 4 * S * S), m = 1 / (2 * epsilon);
  GicpScales k;
  k.quadratic = fixedPointScale(S * S * m, n);
  k.linear = fixedPointScale(S * std::sqrt(D2) * m, n);
  k.squared = fixedPointScale(D2, n);
  k.weighted = fixedPointScale(D2 * m, n);
  k.spread = fixedPointScale(S * S * D2 * m * m, n);
  return k;
}

namespace {
// GICP's second triangle, sum g g^T, after its two scalars.
constexpr int kSpreadSlot = FPPS_SLOT_SCALARS + 2;
static_assert(std::tuple_size<GicpSums>::value == kSpreadSlot + FPPS_TRIANGLE_SLOTS, "GicpSums is addGicp's layout");

// value * scale rounded to the nearest integer, ties to even: one
// cvtsd2si in the default rounding mode where there is SSE2 (the same
// integer as nearbyint's, without its call: 50 a correspondence).
std::int64_t fixed(double value, float scale) {
#if defined(__x86_64__)
  return std::int64_t(_mm_cvtsd_si64(_mm_set_sd(value * double(scale))));
#else
  return std::int64_t(std::nearbyint(value * double(scale)));
#endif
}
}  // namespace

void addGicp(GicpSums& sums, const GicpScales& k, const Eigen::Matrix3d& R, const float* s, const float* t,
             const float* source_plane, const float* target_plane, double epsilon, bool spread) {
  const Eigen::Matrix3d C =
      gicpCovariance(target_plane, epsilon) + R * gicpCovariance(source_plane, epsilon) * R.transpose();
  const Eigen::Matrix3d M = C.inverse();
  const Eigen::Vector3d p(s[0], s[1], s[2]);
  const Eigen::Vector3f df(t[0] - s[0], t[1] - s[1], t[2] - s[2]);
  const Eigen::Vector3d d = df.cast<double>();
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>() << 0, p.z(), -p.y(), -p.z(), 0, p.x(), p.y(), -p.x(), 0;  // -[s]x
  J.rightCols<3>().setIdentity();
  const Eigen::Matrix<double, 6, 3> JtM = J.transpose() * M;
  const Eigen::Matrix<double, 6, 6> H = JtM * J;
  const Eigen::Matrix<double, 6, 1> b = JtM * d;
  sums[FPPS_SLOT_COUNT] += 1;
  addTriangle(sums.data() + FPPS_SLOT_MATRIX, H, [&](double v) { return fixed(v, k.quadratic); });
  for (int r = 0; r < 6; ++r) sums[std::size_t(FPPS_SLOT_VECTOR + r)] += fixed(b(r), k.linear);
  sums[FPPS_SLOT_SCALARS] += fixed(double(df.squaredNorm()), k.squared);
  sums[FPPS_SLOT_SCALARS + 1] += fixed(d.dot(M * d), k.weighted);
  if (spread) addTriangle(sums.data() + kSpreadSlot, b * b.transpose(), [&](double v) { return fixed(v, k.spread); });
}

GicpSystem toGicpSystem(const GicpSums& sums, const GicpScales& k) {
  GicpSystem g;
  g.count = std::uint64_t(sums[FPPS_SLOT_COUNT]);
  g.H = readTriangle(sums.data() + FPPS_SLOT_MATRIX, k.quadratic);
  g.b = readVector(sums.data() + FPPS_SLOT_VECTOR, k.linear);
  g.sum_squared_distance = double(sums[FPPS_SLOT_SCALARS]) / k.squared;
  g.sum_weighted = double(sums[FPPS_SLOT_SCALARS + 1]) / k.weighted;
  g.gradient_spread = readTriangle(sums.data() + kSpreadSlot, k.spread);
  return g;
}

GicpEstimate solveGicp(const GicpSystem& g) {
  GicpEstimate e;
  e.degenerate = isRankDeficient(g.H);
  const Eigen::Matrix<double, 6, 1> x = g.H.ldlt().solve(g.b);
  const Eigen::Vector3d w = x.head<3>();
  const double angle = w.norm();
  if (angle > 0) e.transform.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  e.transform.topRightCorner<3, 1>() = x.tail<3>();
  if (!e.transform.allFinite()) e.degenerate = true, e.transform.setIdentity();
  return e;
}

}  // namespace fpps
