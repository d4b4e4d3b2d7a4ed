#include "fpps/moments.h"

namespace fpps {

void Moments::add(const float* s, const float* t, double d2) {
  const Eigen::Vector3d sd(s[0], s[1], s[2]), td(t[0], t[1], t[2]);
  ++count;
  sum_source += sd;
  sum_target += td;
  sum_target_source.noalias() += td * sd.transpose();
  sum_squared_distance += d2;
}

Moments& Moments::operator+=(const Moments& o) {
  count += o.count;
  sum_source += o.sum_source;
  sum_target += o.sum_target;
  sum_target_source += o.sum_target_source;
  sum_squared_distance += o.sum_squared_distance;
  return *this;
}

}  // namespace fpps
