#include "fpps/moments.h"

namespace fpps {

void Moments::add(const float* s, const float* t, double d2) {
  const Eigen::Vector3d sd = Eigen::Vector3d(s[0], s[1], s[2]) - origin;
  const Eigen::Vector3d td = Eigen::Vector3d(t[0], t[1], t[2]) - origin;
  ++count;
  sum_source += sd;
  sum_target += td;
  sum_target_source.noalias() += td * sd.transpose();
  sum_squared_distance += d2;
}

}  // namespace fpps
