#ifndef FPPS_GRID_SEARCH_H
#define FPPS_GRID_SEARCH_H
#include "fpps_common.h"

/* ---- Uniform grid over the target (exact search within the max distance) ----
 * Targets are sorted by cell in (z, y, x) order, stably, so the cells of one
 * row (fixed y and z) and their points are contiguous. A row is cut into
 * segments of FPPS_SEGMENT cells along x. An occupied segment has an entry
 * of two words: the first index of its run in span_start, and its first
 * cell's x plus (number of cells to its last, less one) << 24; span_start[run + x - x0]
 * is where the points of its cells from x on start (the entry at the length
 * ends it), so any run of cells in a row is one range found by two reads. The
 * entry of segment (iy, iz, ix / FPPS_SEGMENT) sits in a dense table (at
 * (iz * dims_y + iy) * blocks + block; FPPS_NO_SEGMENT where empty) or, when
 * that would be too large, in an open-addressing hash of packed keys (at the
 * probe slot whose seg_keys entry matches). */
#define FPPS_NO_SEGMENT 0xffffffffu
#define FPPS_LANES 8        /* the grid pads its coordinate arrays by this many (fpps_normals.h reads past spans) */
#define FPPS_SEGMENT_BITS 8 /* 256 cells along x (128 cubes) */
#define FPPS_SEGMENT (1 << FPPS_SEGMENT_BITS)
#define FPPS_GRID_EMPTY_KEY 0xffffffffffffffffUL
#ifndef __OPENCL_C_VERSION__
constexpr fpps_u64 FPPS_GRID_EMPTY_KEY_VALUE = FPPS_GRID_EMPTY_KEY;
#endif

/* Cells are split_x times finer along x than across (a power of two, so
 * the x scales are exact multiples of the others; FPPS_X_SPLIT unless float
 * coordinates cannot resolve cells that fine): a row's scan is clipped to
 * the ball in x that much more closely, at the same number of rows. */
#define FPPS_X_SPLIT 2

/* Everything the grid search reads, as one argument. */
typedef struct {
  float origin[3], cell, inv_cell; /* cell: along y and z */
  float cell_x, inv_cell_x;        /* along x: cell / split_x */
  int split_x;
  float slack; /* how far float round-off can put a point outside its cell: bounds subtract it */
  int dims[3];
  fpps_u32 seg_mask;                     /* 0: dense segment table, else hash slots - 1 */
  FPPS_GLOBAL const fpps_u32* seg_table; /* two words a slot */
  FPPS_GLOBAL const fpps_u64* seg_keys;
  FPPS_GLOBAL const fpps_u32* span_start;
  FPPS_GLOBAL const float *tx, *ty, *tz;
  FPPS_GLOBAL const int* original;
} fpps_grid;

#ifdef __OPENCL_C_VERSION__
/* The grid as kernel arguments (grid_origin: xyz and cell size; grid_scale:
 * 1 / cell, the slack, and x's cell and 1 / cell; grid_dims: cells per axis
 * and the segment hash mask), and the
 * fpps_grid they make. One list for every kernel that searches the grid. */
#define FPPS_GRID_PARAMS                                                                                       \
  float4 grid_origin, float4 grid_scale, int4 grid_dims, int reach, __global const uint *restrict seg_table,   \
      __global const ulong *restrict seg_keys, __global const uint *restrict span_start,                       \
      __global const float *restrict tx, __global const float *restrict ty, __global const float *restrict tz, \
      __global const int *restrict original
#define FPPS_GRID_FROM_PARAMS                                                                               \
  {                                                                                                         \
    {grid_origin.x, grid_origin.y, grid_origin.z}, grid_origin.w, grid_scale.x, grid_scale.z, grid_scale.w, \
        (int)(grid_scale.w * grid_origin.w + 0.5f), grid_scale.y, {grid_dims.x, grid_dims.y, grid_dims.z},  \
        (uint)grid_dims.w, seg_table, seg_keys, span_start, tx, ty, tz, original                            \
  }
#endif

/* Cell coordinate along one axis, clamped so far-away points stay representable
 * (any value outside [0, dims) has no cell). */
FPPS_FN int fpps_cell_coord(float x, float origin, float inv_cell) {
  float v = (x - origin) * inv_cell;
  v = v >= -2.0f ? v : -2.0f; /* selects, not branches: NaN too gives -2 */
  v = v < 4194304.0f ? v : 4194304.0f;
  const int i = (int)v;              /* toward zero; floor is one less for negative non-integers */
  return i - ((float)i > v ? 1 : 0); /* (not a select of i - 1 or i: GCC vectorises this one with AVX2) */
}

FPPS_FN fpps_u64 fpps_segment_key(int iy, int iz, int block) {
  return ((fpps_u64)(fpps_u32)iz << 42) | ((fpps_u64)(fpps_u32)iy << 21) | (fpps_u64)(fpps_u32)block;
}

FPPS_FN fpps_u32 fpps_hash(fpps_u64 key) {
  key ^= key >> 31;
  key *= 0x7fb5d329728ea185UL;
  key ^= key >> 27;
  return (fpps_u32)key;
}

FPPS_FN int fpps_blocks(const fpps_grid* g) {
  return (g->dims[0] + FPPS_SEGMENT - 1) >> FPPS_SEGMENT_BITS;
}

/* The table slot of segment (iy, iz, block), or -1 where it is empty. */
FPPS_FN fpps_i64 fpps_find_segment(const fpps_grid* g, int iy, int iz, int block) {
  if (iy < 0 || iz < 0 || block < 0 || iy >= g->dims[1] || iz >= g->dims[2] || block >= fpps_blocks(g)) return -1;
  if (g->seg_mask == 0) {
    const fpps_i64 slot = ((fpps_i64)iz * g->dims[1] + iy) * fpps_blocks(g) + block;
    return g->seg_table[2 * slot] == FPPS_NO_SEGMENT ? -1 : slot;
  }
  const fpps_u64 key = fpps_segment_key(iy, iz, block);
  for (fpps_u32 slot = fpps_hash(key) & g->seg_mask;; slot = (slot + 1) & g->seg_mask) {
    if (g->seg_keys[slot] == key) return (fpps_i64)slot;
    if (g->seg_keys[slot] == FPPS_GRID_EMPTY_KEY) return -1;
  }
}

/* The sorted points of the cells x_lo .. x_hi of row (iy, iz) that lie in
 * segment `block`: [*begin, *end), empty if none. */
FPPS_FN void fpps_segment_span(const fpps_grid* g, int iy, int iz, int block, int x_lo, int x_hi, fpps_u32* begin,
                               fpps_u32* end) {
  const fpps_i64 slot = fpps_find_segment(g, iy, iz, block);
  *begin = *end = 0;
  if (slot < 0) return;
  const fpps_u32 run = g->seg_table[2 * slot], packed = g->seg_table[2 * slot + 1];
  const int x0 = (int)(packed & 0xffffffu), len = (int)(packed >> 24) + 1;
  const int i0 = x_lo - x0 < 0 ? 0 : (x_lo - x0 > len ? len : x_lo - x0);
  const int i1 = x_hi + 1 - x0 < 0 ? 0 : (x_hi + 1 - x0 > len ? len : x_hi + 1 - x0);
  *begin = g->span_start[run + (fpps_u32)i0];
  *end = g->span_start[run + (fpps_u32)i1];
}

/* The least squared distance's bits (non-negative floats order as their
 * bits) from s to the points [begin, end), in a loop that vectorises. */
FPPS_FN fpps_u32 fpps_span_least_bits(const float* s, const fpps_grid* g, fpps_u32 begin, fpps_u32 end) {
  FPPS_GLOBAL const float* rx = g->tx + begin;
  FPPS_GLOBAL const float* ry = g->ty + begin;
  FPPS_GLOBAL const float* rz = g->tz + begin;
  const float sx = s[0], sy = s[1], sz = s[2];
  const int count = (int)(end - begin);
  fpps_u32 least = 0xffffffffu;
  for (int j = 0; j < count; ++j) {
    const float dx = sx - rx[j], dy = sy - ry[j], dz = sz - rz[j];
    const fpps_u32 bits = FPPS_FLOAT_BITS(dx * dx + dy * dy + dz * dz); /* as fpps_distance2 */
    least = bits < least ? bits : least;
  }
  return least;
}

/* The nearest target to s among the points [begin, end), folded into *best
 * (ties to the lowest original index), the least key (distance bits,
 * original index), which orders exactly as (distance, index). Two passes
 * that vectorise: the least distance's bits (fpps_span_least_bits), then,
 * only when that can beat the best so far, the lowest original index at that
 * distance and where its point lies. */
FPPS_SPAN_FN void fpps_scan_span(const float* s, const fpps_grid* g, fpps_u32 begin, fpps_u32 end, int* best,
                                 float* best_d2, int* best_original) {
  FPPS_GLOBAL const float* rx = g->tx + begin;
  FPPS_GLOBAL const float* ry = g->ty + begin;
  FPPS_GLOBAL const float* rz = g->tz + begin;
  FPPS_GLOBAL const int* ro = g->original + begin;
  const float sx = s[0], sy = s[1], sz = s[2];
  const int count = (int)(end - begin);
  const fpps_u32 least = fpps_span_least_bits(s, g, begin, end);
  const fpps_u32 before = FPPS_FLOAT_BITS(*best_d2);
  if (least > before) return;
  /* At the least distance: the lowest original, the best's own if it ties. */
  int omin = least == before ? *best_original : FPPS_NO_INDEX;
  const int floor = omin;
  for (int j = 0; j < count; ++j) {
    const float dx = sx - rx[j], dy = sy - ry[j], dz = sz - rz[j];
    const fpps_u32 bits = FPPS_FLOAT_BITS(dx * dx + dy * dy + dz * dz);
    /* FPPS_NO_INDEX (all low bits) unless at the least distance: arithmetic, no branch, so it vectorises */
    const int original = (int)((fpps_u32)ro[j] | ((fpps_u32)(bits != least) * (fpps_u32)FPPS_NO_INDEX));
    omin = original < omin ? original : omin;
  }
  if (omin == floor) return;
  int at = 0;
  while (ro[at] != omin) ++at;
  *best_d2 = FPPS_BITS_FLOAT(least);
  *best = (int)begin + at;
  *best_original = omin;
}

/* Folds the cells x0 .. x1 (x0 >= 0; none if x1 < x0) of row (iy, iz) into
 * *best, segment by segment; `scanned`, when not null, counts candidates. */
FPPS_FN void fpps_scan_row(const float* s, const fpps_grid* g, int iy, int iz, int x0, int x1, int* best,
                           float* best_d2, int* best_original, fpps_u32* scanned) {
  for (int block = x0 >> FPPS_SEGMENT_BITS; x0 <= x1 && block <= x1 >> FPPS_SEGMENT_BITS; ++block) {
    fpps_u32 begin, end;
    fpps_segment_span(g, iy, iz, block, x0, x1, &begin, &end);
    if (begin == end) continue;
    if (scanned) *scanned += end - begin;
    fpps_scan_span(s, g, begin, end, best, best_d2, best_original);
  }
}

FPPS_FN int fpps_clamp(int v, int lo, int hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

/* The cells x0 .. x1 of row (c[1] + oy, c[2] + oz) that a ball of squared
 * radius `limit` about s can reach (within `reach` of the own cell c; lo and
 * hi: s's distances to its own cell's faces); 0 when none can. Gaps are
 * loosened by the grid's slack (a bound must never exceed a true distance). */
FPPS_FN int fpps_row_reach(const float* s, const fpps_grid* g, const int* c, const float* lo, const float* hi, int oy,
                           int oz, float limit, int reach, int* x0, int* x1) {
  const float cell = g->cell, slack = g->slack;
  const float gy = (oy < 0 ? lo[1] + (float)(-oy - 1) * cell : (oy > 0 ? hi[1] + (float)(oy - 1) * cell : 0)) - slack;
  const float gz = (oz < 0 ? lo[2] + (float)(-oz - 1) * cell : (oz > 0 ? hi[2] + (float)(oz - 1) * cell : 0)) - slack;
  const float w2 = limit - (gy > 0 ? gy * gy : 0.0f) - (gz > 0 ? gz * gz : 0.0f);
  if (w2 < 0) return 0; /* the row's slab is beyond the ball */
  const float w = FPPS_SQRT(w2) + slack;
  const int reach_x = reach * g->split_x;
  *x0 = fpps_clamp(fpps_cell_coord(s[0] - w, g->origin[0], g->inv_cell_x), c[0] - reach_x, c[0]);
  *x1 = fpps_clamp(fpps_cell_coord(s[0] + w, g->origin[0], g->inv_cell_x), c[0], c[0] + reach_x);
  if (*x0 < 0) *x0 = 0;
  return *x1 >= 0 && *x0 < g->dims[0];
}

/* s's cell c, and its distances lo and hi to the cell's lower and upper faces. */
FPPS_FN void fpps_locate(const float* s, const fpps_grid* g, int* c, float* lo, float* hi) {
  for (int a = 0; a < 3; ++a) {
    const float cell = a ? g->cell : g->cell_x;
    c[a] = fpps_cell_coord(s[a], g->origin[a], a ? g->inv_cell : g->inv_cell_x);
    lo[a] = s[a] - (g->origin[a] + (float)c[a] * cell);
    hi[a] = (g->origin[a] + (float)(c[a] + 1) * cell) - s[a];
  }
}

/* The rows (y0..y1, z0..z1) a ball of squared radius `limit` about s can reach. */
FPPS_FN void fpps_row_box(const float* s, const fpps_grid* g, const int* c, float limit, int reach, int* box) {
  const float rho = FPPS_SQRT(limit) + g->slack;
  box[0] = fpps_clamp(fpps_cell_coord(s[1] - rho, g->origin[1], g->inv_cell), c[1] - reach, c[1]);
  box[1] = fpps_clamp(fpps_cell_coord(s[1] + rho, g->origin[1], g->inv_cell), c[1], c[1] + reach);
  box[2] = fpps_clamp(fpps_cell_coord(s[2] - rho, g->origin[2], g->inv_cell), c[2] - reach, c[2]);
  box[3] = fpps_clamp(fpps_cell_coord(s[2] + rho, g->origin[2], g->inv_cell), c[2], c[2] + reach);
}

/* The nearest target to s within the max distance (exactly; another target
 * may be reported when none is that near), ties to the lowest original index,
 * among the cells within `reach` of s's own (reach cells span a little more
 * than the max distance). The own row is scanned first, then the rows of the
 * box around the ball of the best so far, each clipped along x to the ball.
 * `hint` (a sorted index or FPPS_NO_INDEX), typically the previous match,
 * bounds the ball from the start; any hint leaves the result unchanged.
 * `scanned`, when not null, counts the candidates examined. */
FPPS_FN void fpps_grid_nearest(const float* s, const fpps_grid* g, int reach, float max_d2, int hint, int* best,
                               float* best_d2, fpps_u32* scanned) {
  int c[3];
  float lo[3], hi[3];
  fpps_locate(s, g, c, lo, hi);
  *best = FPPS_NO_INDEX;
  *best_d2 = hint == FPPS_NO_INDEX ? INFINITY : fpps_distance2(s, g->tx[hint], g->ty[hint], g->tz[hint]);
  int best_original = FPPS_NO_INDEX;
  /* Without a hint, the own cell first (a bound for the rest; the own row
   * then skips it). */
  const int own_first = hint == FPPS_NO_INDEX && c[0] >= 0 && c[0] < g->dims[0];
  if (own_first) fpps_scan_row(s, g, c[1], c[2], c[0], c[0], best, best_d2, &best_original, scanned);
  for (int pass = 0; pass < 2; ++pass) {
    /* Pass 0: the own row; pass 1: every other row of the box around the ball. */
    int box[4] = {c[1], c[1], c[2], c[2]};
    if (pass) fpps_row_box(s, g, c, *best_d2 < max_d2 ? *best_d2 : max_d2, reach, box);
    for (int iz = box[2]; iz <= box[3]; ++iz)
      for (int iy = box[0]; iy <= box[1]; ++iy) {
        if (pass && iy == c[1] && iz == c[2]) continue;
        int x0, x1;
        if (!fpps_row_reach(s, g, c, lo, hi, iy - c[1], iz - c[2], *best_d2 < max_d2 ? *best_d2 : max_d2, reach, &x0,
                            &x1))
          continue;
        if (!pass && own_first) { /* the own row around the own cell */
          fpps_scan_row(s, g, iy, iz, x0, c[0] - 1, best, best_d2, &best_original, scanned);
          fpps_scan_row(s, g, iy, iz, c[0] + 1, x1, best, best_d2, &best_original, scanned);
        } else {
          fpps_scan_row(s, g, iy, iz, x0, x1, best, best_d2, &best_original, scanned);
        }
      }
  }
}

#endif /* FPPS_GRID_SEARCH_H */
