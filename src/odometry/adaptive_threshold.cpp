#include "fpps/adaptive_threshold.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fpps {

AdaptiveThreshold::AdaptiveThreshold(double initial, double min_motion, double max_range, std::size_t window)
    : initial_(initial), min_motion_(min_motion), max_range_(max_range), window_(window) {
  if (!(initial > 0) || !(min_motion >= 0) || !(max_range >= 0))
    throw std::invalid_argument("fpps: adaptive threshold needs initial sigma > 0, min motion >= 0, range >= 0");
}

void AdaptiveThreshold::update(const Pose& d, double range) {
  const double lever = max_range_ > 0 ? max_range_ : range;
  if (!(lever > 0)) throw std::invalid_argument("fpps: adaptive threshold: no range to measure the rotation at");
  // A rotation by theta moves a point at the lever arm by 2 r sin(theta / 2).
  const double theta = Eigen::AngleAxisd(Eigen::Matrix3d(d.topLeftCorner<3, 3>())).angle();
  const double error = d.topRightCorner<3, 1>().norm() + 2.0 * lever * std::sin(0.5 * theta);
  if (!(error > min_motion_)) return;
  ++samples_;
  if (!window_) {
    sse_ += error * error;
    return;
  }
  latest_.push_back(error * error);
  if (latest_.size() > window_) latest_.pop_front();
}

double AdaptiveThreshold::sigma() const {
  if (!samples_) return initial_;
  if (!window_) return std::sqrt(sse_ / double(samples_));
  double sum = 0;  // summed anew: no drift from adding and removing
  for (double e : latest_) sum += e;
  return std::sqrt(sum / double(latest_.size()));
}

}  // namespace fpps
