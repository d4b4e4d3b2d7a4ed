/* The sums a correspondence adds: the 17 fixed-point moments of
 * point-to-point ICP and the 30 of the point-to-plane linear system. */
#ifndef FPPS_MOMENTS_H
#define FPPS_MOMENTS_H
#include "fpps_common.h"

/* Adds one correspondence to the 17 fixed-point sums. o: origin; k: scales
 * (linear, product, squared), powers of two chosen so nothing overflows. */
FPPS_FN void fpps_add(fpps_i64* acc, const float* s, const float* t, float d2, const float* o, const float* k) {
  FPPS_HLS(INLINE)
  const float sc[3] = {s[0] - o[0], s[1] - o[1], s[2] - o[2]};
  const float tc[3] = {t[0] - o[0], t[1] - o[1], t[2] - o[2]};
  acc[0] += 1;
  for (int i = 0; i < 3; ++i) {
    acc[1 + i] += FPPS_FIXED(sc[i] * k[0]);
    acc[4 + i] += FPPS_FIXED(tc[i] * k[0]);
    for (int j = 0; j < 3; ++j) {
      const float p = tc[i] * sc[j];
      acc[7 + 3 * i + j] += FPPS_FIXED(p * k[1]);
    }
  }
  acc[16] += FPPS_FIXED(d2 * k[2]);
}

/* A 6-parameter system's sums, laid out once (point-to-plane's here, GICP's
 * on the host, and their readers): the count, the upper triangle of a
 * symmetric 6x6 by rows, a 6-vector, then the cost's scalars (GICP appends a
 * second triangle after its two). */
#define FPPS_SLOT_COUNT 0
#define FPPS_SLOT_MATRIX 1
#define FPPS_TRIANGLE_SLOTS 21
#define FPPS_SLOT_VECTOR (FPPS_SLOT_MATRIX + FPPS_TRIANGLE_SLOTS)
#define FPPS_SLOT_SCALARS (FPPS_SLOT_VECTOR + 6)

/* Point-to-plane (PCL's TransformationEstimationPointToPlaneLLS): for a
 * correspondence s -> t with target normal n, the row of the linear system
 * j = (s x n, n) (with PCL's sign convention: a = nz sy - ny sz, ...) and
 * the right-hand side d = n.t - n.s. The 30 sums: count, the upper triangle
 * of sum w j j^T (21, row-major), sum w j d (6), sum |t - s|^2, sum d^2. A
 * zero normal (a neighbourhood too degenerate to have one) adds nothing but
 * the count and distance, as PCL skips NaN normals in its estimate.
 * k: scales (j j^T, j d, squared distances) and the Huber threshold k[3]:
 * with k[3] > 0 a residual beyond it weighs w = k[3] / |d| (iteratively
 * reweighted least squares; 0: w = 1, PCL's plain least squares). */
#define FPPS_PLANE_SLOTS (FPPS_SLOT_SCALARS + 2)
FPPS_FN void fpps_add_plane(fpps_i64* acc, const float* s, const float* t, const float* n, float d2, const float* k) {
  FPPS_HLS(INLINE)
  const float a = n[2] * s[1] - n[1] * s[2], b = n[0] * s[2] - n[2] * s[0], c = n[1] * s[0] - n[0] * s[1];
  const float d = n[0] * t[0] + n[1] * t[1] + n[2] * t[2] - n[0] * s[0] - n[1] * s[1] - n[2] * s[2];
  const float j[6] = {a, b, c, n[0], n[1], n[2]};
  const float w = k[3] > 0 && FPPS_ABS(d) > k[3] ? k[3] / FPPS_ABS(d) : 1.0f, wd = w * d;
  int slot = FPPS_SLOT_MATRIX;
  acc[FPPS_SLOT_COUNT] += 1;
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) {
      const float p = (w * j[r]) * j[q];
      acc[slot++] += FPPS_FIXED(p * k[0]);
    }
  for (int r = 0; r < 6; ++r) {
    const float p = j[r] * wd;
    acc[FPPS_SLOT_VECTOR + r] += FPPS_FIXED(p * k[1]);
  }
  acc[FPPS_SLOT_SCALARS] += FPPS_FIXED(d2 * k[2]);
  const float dd = d * d;
  acc[FPPS_SLOT_SCALARS + 1] += FPPS_FIXED(dd * k[2]);
}

/* Records the match of source point i (sorted target `at`, reported as
 * `reported`) and adds it to acc if it is an inlier: its 17 moments. The PE
 * array's record (no normals pointer reaches synthesis). */
FPPS_FN void fpps_record_point(fpps_i64* acc, fpps_u32 i, const float* s, int at, int reported, float d2,
                               FPPS_GLOBAL const float* tx, FPPS_GLOBAL const float* ty, FPPS_GLOBAL const float* tz,
                               const float* o, const float* k, float max_d2, FPPS_GLOBAL int* best_index,
                               FPPS_GLOBAL float* best_dist) {
  FPPS_HLS(INLINE)
  best_index[i] = reported;
  best_dist[i] = d2;
  if (at == FPPS_NO_INDEX || !(d2 <= max_d2)) return;
  const float t[3] = {tx[at], ty[at], tz[at]};
  fpps_add(acc, s, t, d2, o, k);
}

/* The fused passes by id (the host's FusedCost): point-to-point's moments,
 * point-to-plane's system. */
#define FPPS_COST_MOMENTS 0
#define FPPS_COST_PLANE 1

/* The same for the pass `cost` names: FPPS_COST_PLANE adds its 30 plane sums
 * with target normals (indexed by reported index, 4 floats each). */
FPPS_FN void fpps_record(fpps_i64* acc, fpps_u32 i, const float* s, int at, int reported, float d2,
                         FPPS_GLOBAL const float* tx, FPPS_GLOBAL const float* ty, FPPS_GLOBAL const float* tz,
                         const float* o, const float* k, float max_d2, FPPS_GLOBAL int* best_index,
                         FPPS_GLOBAL float* best_dist, int cost, FPPS_GLOBAL const float* normals) {
  if (cost != FPPS_COST_PLANE) {
    fpps_record_point(acc, i, s, at, reported, d2, tx, ty, tz, o, k, max_d2, best_index, best_dist);
    return;
  }
  best_index[i] = reported;
  best_dist[i] = d2;
  if (at == FPPS_NO_INDEX || !(d2 <= max_d2)) return;
  const float t[3] = {tx[at], ty[at], tz[at]};
  const float n[3] = {normals[4 * reported], normals[4 * reported + 1], normals[4 * reported + 2]};
  fpps_add_plane(acc, s, t, n, d2, k);
}

#endif /* FPPS_MOMENTS_H */
