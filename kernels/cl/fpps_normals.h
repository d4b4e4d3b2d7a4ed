#ifndef FPPS_NORMALS_H
#define FPPS_NORMALS_H
#include "fpps_grid_search.h"

/* ---- Normals: PCA of a point's neighbours within a radius ----
 * Sums are taken about the query point in float, in the grid's order (rows
 * z-major, then y, then x), and the eigenvectors by cyclic Jacobi rotations
 * with + - * / and sqrt only: with contraction off (and correctly rounded
 * division and square root on devices) host and devices give the same bits. */

/* The unit eigenvector of the smallest eigenvalue of the symmetric matrix
 * (a00 a01 a02 a11 a12 a22) in n, and the eigenvalues ascending in ev. */
FPPS_FN void fpps_smallest_eigenvector(const float* a6, float* n, float* ev) {
  float a[3][3] = {{a6[0], a6[1], a6[2]}, {a6[1], a6[3], a6[4]}, {a6[2], a6[4], a6[5]}};
  float v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int sweep = 0; sweep < 8; ++sweep) {
    const float off = FPPS_ABS(a[0][1]) + FPPS_ABS(a[0][2]) + FPPS_ABS(a[1][2]);
    if (!(off > 1e-7f * (FPPS_ABS(a[0][0]) + FPPS_ABS(a[1][1]) + FPPS_ABS(a[2][2])))) break; /* diagonal enough */
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        const float apq = a[p][q];
        if (apq == 0.0f) continue;
        /* The rotation that zeroes a[p][q]: t = tan(phi), the smaller root. */
        const float theta = (a[q][q] - a[p][p]) / (2.0f * apq);
        const float at = theta < 0 ? -theta : theta;
        float t = at > 1e18f ? 0.5f / at : 1.0f / (at + FPPS_SQRT(theta * theta + 1.0f));
        if (theta < 0) t = -t;
        const float c = 1.0f / FPPS_SQRT(t * t + 1.0f), sn = t * c;
        for (int k = 0; k < 3; ++k) { /* A <- A J (columns p, q) */
          const float akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - sn * akq;
          a[k][q] = sn * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) { /* A <- J^T A (rows p, q) */
          const float apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - sn * aqk;
          a[q][k] = sn * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) { /* V <- V J */
          const float vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - sn * vkq;
          v[k][q] = sn * vkp + c * vkq;
        }
      }
  }
  int order[3] = {0, 1, 2};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2 - i; ++j)
      if (a[order[j + 1]][order[j + 1]] < a[order[j]][order[j]]) {
        const int t = order[j];
        order[j] = order[j + 1];
        order[j + 1] = t;
      }
  for (int k = 0; k < 3; ++k) {
    ev[k] = a[order[k]][order[k]];
    n[k] = v[k][order[0]];
  }
  const float len = FPPS_SQRT(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int k = 0; k < 3; ++k) n[k] = n[k] / len;
}

/* The normal of p from sums over its neighbours q = t - p: sum q (3), sum q q^T
 * (upper triangle, 6) and their count, in sum[10] (see fpps_point_normal). */
FPPS_FN void fpps_normal_from_sums(const float* sum, int min_neighbors, const float* p, const float* viewpoint,
                                   float* out) {
  for (int a = 0; a < 4; ++a) out[a] = 0.0f;
  const int count = (int)sum[9]; /* exact: whole numbers below 2^24 */
  if (count < min_neighbors) return;
  const float inv = 1.0f / (float)count, mean[3] = {sum[0] * inv, sum[1] * inv, sum[2] * inv};
  const float cov[6] = {sum[3] * inv - mean[0] * mean[0], sum[4] * inv - mean[0] * mean[1],
                        sum[5] * inv - mean[0] * mean[2], sum[6] * inv - mean[1] * mean[1],
                        sum[7] * inv - mean[1] * mean[2], sum[8] * inv - mean[2] * mean[2]};
  float n[3], ev[3];
  fpps_smallest_eigenvector(cov, n, ev);
  if (!(ev[1] > 1e-6f * ev[2])) return;
  const float view = n[0] * (viewpoint[0] - p[0]) + n[1] * (viewpoint[1] - p[1]) + n[2] * (viewpoint[2] - p[2]);
  const float sign = view < 0 ? -1.0f : 1.0f;
  for (int a = 0; a < 3; ++a) out[a] = sign * n[a];
  out[3] = 1.0f;
}

/* The normal of p (xyz, then w = 1) from its neighbours within sqrt(r2) in
 * grid g (whose cells, times reach, span the radius): PCL's convention, the
 * smallest principal direction, turned towards the viewpoint. Fewer than
 * min_neighbors neighbours, or collinear ones (the middle eigenvalue ~0 next
 * to the largest), give no normal: a zero vector and w = 0. */
FPPS_FN void fpps_point_normal(const float* p, const fpps_grid* g, int reach, float r2, int min_neighbors,
                               const float* viewpoint, float* out) {
  int c[3], box[4];
  float lo[3], hi[3];
  fpps_locate(p, g, c, lo, hi);
  fpps_row_box(p, g, c, r2, reach, box);
  /* Sums of q and of q q^T (upper triangle), q = t - p, in FPPS_LANES
   * interleaved partial sums (a span's k-th point into lane k mod
   * FPPS_LANES; a far point, or a lane past the span's end, adds zeros: the
   * grid pads its arrays for that), combined in a fixed order: a loop that
   * vectorises, with a result independent of the vector width. */
  float m[9][FPPS_LANES], counts[FPPS_LANES];
  for (int l = 0; l < FPPS_LANES; ++l) {
    counts[l] = 0.0f;
    for (int k = 0; k < 9; ++k) m[k][l] = 0.0f;
  }
  for (int a = 0; a < 4; ++a) out[a] = 0.0f;
  const float px = p[0], py = p[1], pz = p[2];
  for (int iz = box[2]; iz <= box[3]; ++iz)
    for (int iy = box[0]; iy <= box[1]; ++iy) {
      int x0, x1;
      if (!fpps_row_reach(p, g, c, lo, hi, iy - c[1], iz - c[2], r2, reach, &x0, &x1)) continue;
      for (int block = x0 >> FPPS_SEGMENT_BITS; block <= x1 >> FPPS_SEGMENT_BITS; ++block) {
        fpps_u32 begin, end;
        fpps_segment_span(g, iy, iz, block, x0, x1, &begin, &end);
        for (fpps_u32 j0 = begin; j0 < end; j0 += FPPS_LANES) {
          FPPS_GLOBAL const float* rx = g->tx + j0;
          FPPS_GLOBAL const float* ry = g->ty + j0;
          FPPS_GLOBAL const float* rz = g->tz + j0;
          const int left = (int)(end - j0);
          for (int l = 0; l < FPPS_LANES; ++l) {
            const float qx = rx[l] - px, qy = ry[l] - py, qz = rz[l] - pz;
            const float in = l < left && qx * qx + qy * qy + qz * qz <= r2 ? 1.0f : 0.0f;
            const float wx = in * qx, wy = in * qy, wz = in * qz;
            m[0][l] += wx;
            m[1][l] += wy;
            m[2][l] += wz;
            m[3][l] += wx * qx;
            m[4][l] += wx * qy;
            m[5][l] += wx * qz;
            m[6][l] += wy * qy;
            m[7][l] += wy * qz;
            m[8][l] += wz * qz;
            counts[l] += in;
          }
        }
      }
    }
  float sum[10];
  for (int k = 0; k < 10; ++k) { /* lanes added pairwise, in a fixed order */
    float v[FPPS_LANES];
    for (int l = 0; l < FPPS_LANES; ++l) v[l] = k < 9 ? m[k][l] : counts[l];
    for (int width = FPPS_LANES / 2; width > 0; width /= 2)
      for (int l = 0; l < width; ++l) v[l] = v[l] + v[l + width];
    sum[k] = v[0];
  }
  fpps_normal_from_sums(sum, min_neighbors, p, viewpoint, out);
}

#endif /* FPPS_NORMALS_H */
