#include "cloud/point_box.h"

#include <algorithm>

#include "cloud/stream_prefetch.h"

namespace fpps {

PointBox pointBox(const PointCloud& cloud) {
  PointBox b;
  const std::size_t n = cloud.size();
  const float* p = cloud.data();
  if (!n) return b;
  float lo[4], hi[4], probe[4] = {0, 0, 0, 0};
  std::copy_n(p, 4, lo), std::copy_n(p, 4, hi);
  forEachPointStreamed(p, n, [&](std::size_t i) {
    for (int a = 0; a < 4; ++a) {
      lo[a] = p[4 * i + a] < lo[a] ? p[4 * i + a] : lo[a];
      hi[a] = p[4 * i + a] > hi[a] ? p[4 * i + a] : hi[a];
      probe[a] += p[4 * i + a] * 0.0f;
    }
  });
  std::copy_n(lo, 4, b.lo), std::copy_n(hi, 4, b.hi);
  b.probe = probe[0] + probe[1] + probe[2];
  return b;
}

}  // namespace fpps
