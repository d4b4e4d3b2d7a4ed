#include "cloud/point_box.h"

#include <algorithm>
#if defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "cloud/stream_prefetch.h"

namespace fpps {

PointBox pointBox(const PointCloud& cloud) {
  PointBox b;
  const std::size_t n = cloud.size();
  const float* p = cloud.data();
  if (!n) return b;
#if defined(__x86_64__)
  // The four lanes as one vector (GCC leaves the scalar form below unvectorised):
  // minps(v, lo) is v < lo ? v : lo, lane by lane, as below.
  __m128 lo = _mm_loadu_ps(p), hi = lo, probe = _mm_setzero_ps();
  const __m128 zero = _mm_setzero_ps();
  forEachPointStreamed(p, n, [&](std::size_t i) {
    const __m128 v = _mm_loadu_ps(p + 4 * i);
    lo = _mm_min_ps(v, lo);
    hi = _mm_max_ps(v, hi);
    probe = _mm_add_ps(probe, _mm_mul_ps(v, zero));
  });
  float sums[4];
  _mm_storeu_ps(b.lo, lo), _mm_storeu_ps(b.hi, hi), _mm_storeu_ps(sums, probe);
  b.probe = sums[0] + sums[1] + sums[2];
#else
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
#endif
  return b;
}

}  // namespace fpps
