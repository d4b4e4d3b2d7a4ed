#include "fpps/fixed_point_moments.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "cloud/kernel_math.h"
#include "cloud/point_box.h"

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
// A centre for the fixed-point sums and a radius about it that holds every
// point: the bounding box's centre and half diagonal (the scales need a
// bound, not the tightest one); NaN (or inf) in `probe` shows.
std::pair<Eigen::Vector3f, double> boxCentreAndRadius(const float* lo, const float* hi, double probe,
                                                      const char* what) {
  Eigen::Vector3f centre;
  double r2 = 0, off2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double mid = 0.5 * (double(lo[a]) + double(hi[a])), half = 0.5 * (double(hi[a]) - double(lo[a]));
    centre[a] = float(mid);
    r2 += half * half;
    off2 += (double(centre[a]) - mid) * (double(centre[a]) - mid);
  }
  // About the rounded centre.
  const double radius = std::sqrt(r2) + std::sqrt(off2) + probe;
  if (!(radius <= 1e6))
    throw std::invalid_argument(std::string("fpps: ") + what + " cloud spans " + std::to_string(radius) +
                                " m from its centre; float coordinates cannot resolve clouds over 1e6 m");
  return {centre, radius};
}

// The same from the points.
std::pair<Eigen::Vector3f, double> centreAndRadius(const PointCloud& c, const char* what) {
  const PointBox b = pointBox(c);
  return boxCentreAndRadius(b.lo, b.hi, double(b.probe), what);
}
}  // namespace

void MomentBounds::setTarget(const PointCloud& target) {
  std::tie(target_centre_, target_radius_) = centreAndRadius(target, "target");
}

void MomentBounds::setTargetBox(const float lo[3], const float hi[3]) {
  std::tie(target_centre_, target_radius_) = boxCentreAndRadius(lo, hi, 0.0, "target");
}

void MomentBounds::setSource(const PointCloud& source) {
  std::tie(source_centre_, source_radius_) = centreAndRadius(source, "source");
  source_size_ = source.size();
}

void MomentBounds::setSourceBox(const float lo[3], const float hi[3], std::size_t n) {
  std::tie(source_centre_, source_radius_) = boxCentreAndRadius(lo, hi, 0.0, "source");
  source_size_ = n;
}

FixedPointScales MomentBounds::scales(const Eigen::Matrix4f& T, double max_squared_distance) const {
  // Inlier targets lie within target_radius_ of the origin; inlier sources
  // within max distance of them, and never farther than the moved source cloud.
  const Eigen::Vector3f moved_centre = (T * source_centre_.homogeneous()).head<3>();
  const double source_reach = source_radius_ + (moved_centre - target_centre_).cast<double>().norm();
  const double radius =
      std::max(target_radius_, std::min(target_radius_ + std::sqrt(max_squared_distance), source_reach)) * 1.001 + 1e-3;
  return FixedPointScales::choose(target_centre_, radius, max_squared_distance, source_size_);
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
