#include "native_bruteforce.h"

#include <algorithm>
#include <cmath>
#include <limits>
#ifdef __AVX512F__
#include <immintrin.h>
#endif

namespace fpps::bench {

SoaTarget toSoa(const float* p, std::size_t n) {
  SoaTarget t;
  t.blocks = (n + 15) / 16;
  for (auto* v : {&t.x, &t.y, &t.z}) v->assign(16 * t.blocks, std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    t.x[i] = p[4 * i];
    t.y[i] = p[4 * i + 1];
    t.z[i] = p[4 * i + 2];
  }
  return t;
}

void nativeNearest(const SoaTarget& t, const float* q, std::size_t n, int* index, float* d2, int threads) {
  constexpr int R = 8, L = 16;
  const long tiles = long((n + R - 1) / R);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (long tile = 0; tile < tiles; ++tile) {
    float sx[R], sy[R], sz[R], bd[R][L];
    int bi[R][L];
    for (int r = 0; r < R; ++r) {
      const std::size_t i = std::min(n - 1, std::size_t(tile * R + r));
      sx[r] = q[4 * i];
      sy[r] = q[4 * i + 1];
      sz[r] = q[4 * i + 2];
      for (int l = 0; l < L; ++l) {
        bd[r][l] = std::numeric_limits<float>::infinity();
        bi[r][l] = 0x7fffffff;
      }
    }
#ifdef __AVX512F__
    // Hand-vectorised: one zmm per row for best distance and index.
    __m512 vbd[R];
    __m512i vbi[R];
    for (int r = 0; r < R; ++r) {
      vbd[r] = _mm512_set1_ps(std::numeric_limits<float>::infinity());
      vbi[r] = _mm512_set1_epi32(0x7fffffff);
    }
    const __m512i lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    for (std::size_t b = 0; b < t.blocks; ++b) {
      const __m512 X = _mm512_loadu_ps(&t.x[16 * b]), Y = _mm512_loadu_ps(&t.y[16 * b]),
                   Z = _mm512_loadu_ps(&t.z[16 * b]);
      const __m512i idx = _mm512_add_epi32(lanes, _mm512_set1_epi32(int(16 * b)));
      for (int r = 0; r < R; ++r) {
        const __m512 dx = _mm512_sub_ps(X, _mm512_set1_ps(sx[r])), dy = _mm512_sub_ps(Y, _mm512_set1_ps(sy[r])),
                     dz = _mm512_sub_ps(Z, _mm512_set1_ps(sz[r]));
        const __m512 d =
            _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
        const __mmask16 closer = _mm512_cmp_ps_mask(d, vbd[r], _CMP_LT_OQ);
        vbd[r] = _mm512_mask_mov_ps(vbd[r], closer, d);
        vbi[r] = _mm512_mask_mov_epi32(vbi[r], closer, idx);
      }
    }
    for (int r = 0; r < R; ++r) {
      _mm512_storeu_ps(bd[r], vbd[r]);
      _mm512_storeu_si512(bi[r], vbi[r]);
    }
#else
    for (std::size_t b = 0; b < t.blocks; ++b) {
      const float* X = &t.x[16 * b];
      const float* Y = &t.y[16 * b];
      const float* Z = &t.z[16 * b];
      for (int r = 0; r < R; ++r) {
#pragma omp simd
        for (int l = 0; l < L; ++l) {
          const float dx = X[l] - sx[r], dy = Y[l] - sy[r], dz = Z[l] - sz[r];
          const float d = dx * dx + dy * dy + dz * dz;
          const bool closer = d < bd[r][l];
          bd[r][l] = closer ? d : bd[r][l];
          bi[r][l] = closer ? int(16 * b) + l : bi[r][l];
        }
      }
    }
#endif
    for (int r = 0; r < R; ++r) {
      const std::size_t i = std::size_t(tile * R + r);
      if (i >= n) break;
      float best = bd[r][0];
      int at = bi[r][0];
      for (int l = 1; l < L; ++l)
        if (bd[r][l] < best || (bd[r][l] == best && bi[r][l] < at)) {
          best = bd[r][l];
          at = bi[r][l];
        }
      index[i] = at;
      d2[i] = best;
    }
  }
}

}  // namespace fpps::bench
