#include "fpps/fixed_point_moments.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "backend/kernel_math.h"

namespace fpps {
float fixedPointScale(double bound, std::size_t n) {
  const double total = std::max(bound, 1e-30) * double(std::max<std::size_t>(n, 1));
  const int e = std::min(100, static_cast<int>(std::floor(62.0 - std::log2(total))));
  return std::ldexp(1.0f, std::max(e, -120));
}

FixedPointScales FixedPointScales::choose(const Eigen::Vector3f& origin, double radius, double max_squared,
                                          std::size_t n) {
  FixedPointScales k;
  k.origin = origin;
  k.linear = fixedPointScale(radius, n);
  k.product = fixedPointScale(radius * radius, n);
  k.squared = fixedPointScale(std::min(max_squared, 4 * radius * radius), n);
  return k;
}

namespace {
// Centroid (in double) and the largest distance from it: four interleaved
// partial sums and maxima (a fixed order, so always the same bits), which
// run four times faster than one chain of dependent additions.
std::pair<Eigen::Vector3f, double> centroidAndRadius(const PointCloud& c, const char* what) {
  const std::size_t n = c.size();
  const float* p = c.data();
  double sum[4][3] = {}, far[4] = {0, 0, 0, 0};
  const std::size_t whole = n & ~std::size_t(3);
  for (std::size_t i = 0; i < whole; i += 4)
    for (int l = 0; l < 4; ++l)
      for (int a = 0; a < 3; ++a) sum[l][a] += double(p[4 * (i + l) + a]);
  for (std::size_t i = whole; i < n; ++i)
    for (int a = 0; a < 3; ++a) sum[i - whole][a] += double(p[4 * i + a]);
  Eigen::Vector3d centroid;
  for (int a = 0; a < 3; ++a) centroid[a] = (sum[0][a] + sum[1][a]) + (sum[2][a] + sum[3][a]);
  if (n) centroid /= double(n);
  const auto far2 = [&](std::size_t i) {
    const double dx = double(p[4 * i]) - centroid[0], dy = double(p[4 * i + 1]) - centroid[1],
                 dz = double(p[4 * i + 2]) - centroid[2];
    return dx * dx + dy * dy + dz * dz;
  };
  for (std::size_t i = 0; i < whole; i += 4)
    for (int l = 0; l < 4; ++l) far[l] = std::max(far[l], far2(i + std::size_t(l)));
  for (std::size_t i = whole; i < n; ++i) far[0] = std::max(far[0], far2(i));
  const double r2 = std::max(std::max(far[0], far[1]), std::max(far[2], far[3]));
  const double radius = std::sqrt(r2);
  if (!(radius <= 1e6))
    throw std::invalid_argument(std::string("fpps: ") + what + " cloud spans " + std::to_string(radius) +
                                " m from its centroid; float coordinates cannot resolve clouds over 1e6 m");
  return {centroid.cast<float>(), radius};
}
}  // namespace

void MomentBounds::setTarget(const PointCloud& target) {
  std::tie(target_centroid_, target_radius_) = centroidAndRadius(target, "target");
}

void MomentBounds::setSource(const PointCloud& source) {
  std::tie(source_centroid_, source_radius_) = centroidAndRadius(source, "source");
  source_size_ = source.size();
}

FixedPointScales MomentBounds::scales(const Eigen::Matrix4f& T, double max_squared_distance) const {
  // Inlier targets lie within target_radius_ of the origin; inlier sources
  // within max distance of them, and never farther than the moved source cloud.
  const Eigen::Vector3f moved_centroid = (T * source_centroid_.homogeneous()).head<3>();
  const double source_reach = source_radius_ + (moved_centroid - target_centroid_).cast<double>().norm();
  const double radius =
      std::max(target_radius_, std::min(target_radius_ + std::sqrt(max_squared_distance), source_reach)) * 1.001 + 1e-3;
  return FixedPointScales::choose(target_centroid_, radius, max_squared_distance, source_size_);
}

void addFixedPoint(FixedPointSums& sums, const FixedPointScales& k, const float* s, const float* t, float d2) {
  const float scales[3] = {k.linear, k.product, k.squared};
  kernel::fpps_add(sums.data(), s, t, d2, k.origin.data(), scales);
}

Moments toMoments(const FixedPointSums& sums, const FixedPointScales& k) {
  Moments m;
  m.origin = k.origin.cast<double>();
  m.count = static_cast<std::uint64_t>(sums[kCount]);
  for (int i = 0; i < 3; ++i) {
    m.sum_source[i] = double(sums[kSource + i]) / k.linear;
    m.sum_target[i] = double(sums[kTarget + i]) / k.linear;
    for (int j = 0; j < 3; ++j) m.sum_target_source(i, j) = double(sums[kTargetSource + 3 * i + j]) / k.product;
  }
  m.sum_squared_distance = double(sums[kSquaredDistance]) / k.squared;
  return m;
}

}  // namespace fpps
