#include "fpps/deskew.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fpps {

std::vector<float> azimuthTimes(const PointCloud& scan) {
  std::vector<float> t(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f p = scan.point(i);
    t[i] = float(0.5 * (1.0 - std::atan2(double(p.y()), double(p.x())) / M_PI));
  }
  return t;
}

std::vector<float> captureTimes(const PointCloud& scan, const std::vector<float>& times,
                                const std::vector<std::size_t>& kept) {
  if (times.empty()) return azimuthTimes(scan);
  std::vector<float> t(scan.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = times.at(kept.empty() ? i : kept[i]);
  const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
  if (lo == t.end() || !std::isfinite(*lo) || !std::isfinite(*hi))
    throw std::invalid_argument("fpps: deskew: a scan's capture times must be finite");
  const double first = *lo, span = double(*hi) - double(*lo);
  for (float& x : t) x = span > 0 ? float((double(x) - first) / span) : 0.5f;
  return t;
}

PointCloud deskew(const PointCloud& scan, const std::vector<float>& times, const Pose& motion) {
  if (times.size() != scan.size()) throw std::invalid_argument("fpps: deskew needs one time per point");
  const Eigen::AngleAxisd rotation(Eigen::Matrix3d(motion.topLeftCorner<3, 3>()));
  const Eigen::Vector3d translation = motion.topRightCorner<3, 1>();
  PointCloud out;
  out.reserve(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const double s = double(times[i]) - 0.5;
    const Eigen::Vector3d p = scan.point(i).cast<double>();
    const Eigen::Vector3d q = Eigen::AngleAxisd(s * rotation.angle(), rotation.axis()) * p + s * translation;
    out.push_back(q.cast<float>());
  }
  return out;
}

}  // namespace fpps
