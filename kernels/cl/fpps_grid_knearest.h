#ifndef FPPS_GRID_KNEAREST_H
#define FPPS_GRID_KNEAREST_H
#include "fpps_grid_search.h"

/* ---- The k nearest targets of a point, exactly, over the search grid ----
 * Ordered by (squared distance, original index): the tie rule that makes the
 * answer independent of the search, so normals and covariances built from it
 * are the same bits on every backend and at any thread count. The distance is
 * fpps_distance2's, the bits FLANN's L2 gives too. The list (d2, index: k
 * entries each, ascending) is filled shell by shell of cells around the
 * point's own, each row clipped to the ball of the k-th best once there are
 * k; it ends when the k-th best is nearer than any cell not yet visited. */

/* The k-th entry loses to (d, o): a new point enters the list. */
FPPS_FN int fpps_knearest_beats(float d, int o, float kth_d, int kth_o) {
  return d < kth_d || (d == kth_d && o < kth_o);
}

/* Folds the points [begin, end) into the list (*count entries of k). With a
 * full list, a vectorised pass for the least distance first: most spans hold
 * none nearer than the k-th. */
FPPS_SPAN_FN void fpps_knearest_span(const float* s, const fpps_grid* g, fpps_u32 begin, fpps_u32 end, int k, float* d2,
                                     int* index, int* count) {
  FPPS_GLOBAL const float* rx = g->tx + begin;
  FPPS_GLOBAL const float* ry = g->ty + begin;
  FPPS_GLOBAL const float* rz = g->tz + begin;
  FPPS_GLOBAL const int* ro = g->original + begin;
  const float sx = s[0], sy = s[1], sz = s[2];
  const int n = (int)(end - begin);
  if (*count == k && fpps_span_least_bits(s, g, begin, end) > FPPS_FLOAT_BITS(d2[k - 1])) return;
  for (int j = 0; j < n; ++j) {
    const float dx = sx - rx[j], dy = sy - ry[j], dz = sz - rz[j];
    const float d = dx * dx + dy * dy + dz * dz;
    const int o = ro[j];
    if (*count == k && !fpps_knearest_beats(d, o, d2[k - 1], index[k - 1])) continue;
    int at = *count < k ? (*count)++ : k - 1;
    for (; at > 0 && fpps_knearest_beats(d, o, d2[at - 1], index[at - 1]); --at) {
      d2[at] = d2[at - 1];
      index[at] = index[at - 1];
    }
    d2[at] = d;
    index[at] = o;
  }
}

/* Folds the cells x0 .. x1 of row (iy, iz) into the list, segment by segment. */
FPPS_FN void fpps_knearest_row(const float* s, const fpps_grid* g, int iy, int iz, int x0, int x1, int k, float* d2,
                               int* index, int* count) {
  if (x0 < 0) x0 = 0;
  for (int block = x0 >> FPPS_SEGMENT_BITS; x0 <= x1 && block <= x1 >> FPPS_SEGMENT_BITS; ++block) {
    fpps_u32 begin, end;
    fpps_segment_span(g, iy, iz, block, x0, x1, &begin, &end);
    if (begin != end) fpps_knearest_span(s, g, begin, end, k, d2, index, count);
  }
}

FPPS_FN int fpps_max_int(int a, int b) {
  return a > b ? a : b;
}

/* The rows of shell `shell` (every row of the box of cells within `shell`
 * of the own cell c, y and z; split_x times as many along x): its boundary
 * rows whole, the inner rows' two new ends only, each clipped to the ball of
 * the k-th best when the list is full. */
FPPS_FN void fpps_knearest_shell(const float* s, const fpps_grid* g, const int* c, const float* lo, const float* hi,
                                 int shell, int k, float* d2, int* index, int* count) {
  const int sx = g->split_x;
  for (int iz = fpps_max_int(c[2] - shell, 0); iz <= c[2] + shell && iz < g->dims[2]; ++iz)
    for (int iy = fpps_max_int(c[1] - shell, 0); iy <= c[1] + shell && iy < g->dims[1]; ++iy) {
      const int oy = iy - c[1], oz = iz - c[2];
      int x0, x1;
      const float limit = *count == k ? d2[k - 1] : INFINITY;
      if (!fpps_row_reach(s, g, c, lo, hi, oy, oz, limit, shell, &x0, &x1)) continue;
      if (oy == shell || oy == -shell || oz == shell || oz == -shell) {
        fpps_knearest_row(s, g, iy, iz, x0, x1, k, d2, index, count);
      } else { /* visited up to (shell - 1) * sx cells along x */
        const int inner = (shell - 1) * sx;
        const int left = c[0] - inner - 1 < x1 ? c[0] - inner - 1 : x1;
        const int right = c[0] + inner + 1 > x0 ? c[0] + inner + 1 : x0;
        fpps_knearest_row(s, g, iy, iz, x0, left, k, d2, index, count);
        fpps_knearest_row(s, g, iy, iz, right, x1, k, d2, index, count);
      }
    }
}

/* The k nearest targets to s (k >= 1), continuing a list that holds the
 * `count` nearest of the shells below `first_shell` (none: 0, 0): their
 * squared distances and original indices in d2 and index, ascending by
 * (distance, index); returns how many (k, or every target where the grid
 * holds fewer). Exact for any s in or near the grid's box (the shells grow
 * until every cell is covered). */
FPPS_FN int fpps_grid_knearest_from(const float* s, const fpps_grid* g, int k, float* d2, int* index, int count,
                                    int first_shell) {
  int c[3];
  float lo[3], hi[3];
  fpps_locate(s, g, c, lo, hi);
  float gap = lo[0]; /* to the nearest face of the own cell: the box's faces lie shell cells beyond */
  for (int a = 0; a < 3; ++a) {
    gap = lo[a] < gap ? lo[a] : gap;
    gap = hi[a] < gap ? hi[a] : gap;
  }
  const int sx = g->split_x;
  int last = 0; /* the shell that covers every cell */
  last = fpps_max_int(last, (fpps_max_int(c[0], g->dims[0] - 1 - c[0]) + sx - 1) / sx);
  last = fpps_max_int(last, fpps_max_int(c[1], g->dims[1] - 1 - c[1]));
  last = fpps_max_int(last, fpps_max_int(c[2], g->dims[2] - 1 - c[2]));
  for (int shell = first_shell; shell <= last; ++shell) {
    fpps_knearest_shell(s, g, c, lo, hi, shell, k, d2, index, &count);
    /* Every cell beyond the box is at least this far (slack for round-off,
     * and a relative margin for the distances' own). */
    const float beyond = gap + (float)shell * g->cell - g->slack;
    if (count == k && beyond > 0 && d2[k - 1] < beyond * beyond * 0.99999f) break;
  }
  return count;
}

FPPS_FN int fpps_grid_knearest(const float* s, const fpps_grid* g, int k, float* d2, int* index) {
  return fpps_grid_knearest_from(s, g, k, d2, index, 0, 0);
}

#endif /* FPPS_GRID_KNEAREST_H */
