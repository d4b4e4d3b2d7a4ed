#include "cloud/point_box.h"

#include <algorithm>
#if defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "cloud/for_each_part.h"
#include "cloud/stream_prefetch.h"

namespace fpps {
namespace {

// The box of points [from, to) (from < to), lane by lane, and their probe sums.
void boxOf(const float* p, std::size_t from, std::size_t to, float* lo, float* hi, float* probe) {
  p += 4 * from;
  const std::size_t n = to - from;
#if defined(__x86_64__)
  // The four lanes as one vector (GCC leaves the scalar form below unvectorised):
  // minps(v, lo) is v < lo ? v : lo, lane by lane, as below.
  __m128 l = _mm_loadu_ps(p), h = l, s = _mm_setzero_ps();
  const __m128 zero = _mm_setzero_ps();
  forEachPointStreamed(p, n, [&](std::size_t i) {
    const __m128 v = _mm_loadu_ps(p + 4 * i);
    l = _mm_min_ps(v, l);
    h = _mm_max_ps(v, h);
    s = _mm_add_ps(s, _mm_mul_ps(v, zero));
  });
  _mm_storeu_ps(lo, l), _mm_storeu_ps(hi, h), _mm_storeu_ps(probe, s);
#else
  std::copy_n(p, 4, lo), std::copy_n(p, 4, hi), std::fill_n(probe, 4, 0.0f);
  forEachPointStreamed(p, n, [&](std::size_t i) {
    for (int a = 0; a < 4; ++a) {
      lo[a] = p[4 * i + a] < lo[a] ? p[4 * i + a] : lo[a];
      hi[a] = p[4 * i + a] > hi[a] ? p[4 * i + a] : hi[a];
      probe[a] += p[4 * i + a] * 0.0f;
    }
  });
#endif
}

}  // namespace

PointBox pointBox(const PointCloud& cloud) {
  PointBox b;
  const std::size_t n = cloud.size();
  const float* p = cloud.data();
  if (!n) return b;
  // Min, max and the probe's zeros (or NaN) come out the same in any split.
  float lo[kMostParts][4], hi[kMostParts][4], probe[kMostParts][4];
  const int parts = forEachPart(
      n, [&](std::size_t from, std::size_t to, int part) { boxOf(p, from, to, lo[part], hi[part], probe[part]); });
  std::copy_n(lo[0], 4, b.lo), std::copy_n(hi[0], 4, b.hi);
  float sums[4] = {probe[0][0], probe[0][1], probe[0][2], probe[0][3]};
  for (int q = 1; q < parts; ++q)
    for (int a = 0; a < 4; ++a) {
      b.lo[a] = lo[q][a] < b.lo[a] ? lo[q][a] : b.lo[a];
      b.hi[a] = hi[q][a] > b.hi[a] ? hi[q][a] : b.hi[a];
      sums[a] += probe[q][a];
    }
  b.probe = sums[0] + sums[1] + sums[2];
  return b;
}

}  // namespace fpps
