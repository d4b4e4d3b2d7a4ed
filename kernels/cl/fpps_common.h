/* The arithmetic every fpps backend shares, written once in the common subset
 * of OpenCL C and C++: the OpenCL kernels include it, and so does the host
 * (src/backend), so a point is moved, a distance measured, a grid cell found
 * and a moment rounded exactly the same way on every device. Keep it to plain
 * scalars, arrays and pointers; no vector types, no host library calls. */
#ifndef FPPS_COMMON_H
#define FPPS_COMMON_H

#ifdef __OPENCL_C_VERSION__
#define FPPS_GLOBAL __global
#define FPPS_FN static inline
#if defined(__xilinx__) || defined(FPPS_FPGA)
/* v++: rint (round half to even, OpenCL's default mode) and an exact
 * conversion of the integral result, rather than relying on the saturating
 * conversion builtins; the callers' scales keep |v| < 2^63. */
#define FPPS_FIXED(v) ((long)rint(v))
#else
#define FPPS_FIXED(v) convert_long_sat_rte(v)
#endif
#define FPPS_SQRT(v) sqrt(v)
#define FPPS_ABS(v) fabs(v)
typedef long fpps_i64;
typedef uint fpps_u32;
typedef ulong fpps_u64;
#else
#define FPPS_GLOBAL
#define FPPS_FN inline
#define FPPS_FIXED(v) fpps_round_even(v)
#define FPPS_SQRT(v) std::sqrt(v)
#define FPPS_ABS(v) std::fabs(v)
typedef std::int64_t fpps_i64;
typedef std::uint32_t fpps_u32;
typedef std::uint64_t fpps_u64;
/* v rounded to the nearest integer, ties to even (what nearbyint gives in the
 * default mode and convert_long_sat_rte on devices), |v| < 2^63 (callers'
 * scales keep it so), mostly without a libm call: below 2^22 in magnitude,
 * adding and subtracting 1.5 * 2^23 rounds exactly; from 2^23 on a float is
 * an integer; between, halves need nearbyint. */
inline fpps_i64 fpps_round_even_portable(float v) {
  const float magic = 12582912.0f;
  if (v > -4194304.0f && v < 4194304.0f) return static_cast<fpps_i64>((v + magic) - magic);
  if (v > -8388608.0f && v < 8388608.0f) return static_cast<fpps_i64>(std::nearbyint(v));
  return static_cast<fpps_i64>(v);
}
/* On x86-64 one branch-free cvtss2si (the default rounding mode) does it:
 * the sums round 17 or 30 values per correspondence. */
inline fpps_i64 fpps_round_even(float v) {
#if defined(FPPS_HOST_SSE)
  return static_cast<fpps_i64>(_mm_cvtss_si64(_mm_set_ss(v)));
#else
  return fpps_round_even_portable(v);
#endif
}
#endif

#ifdef __OPENCL_C_VERSION__
/* Kernel structure: v++ (__xilinx__, or FPPS_FPGA, which fpps's xclbin build
 * passes, should a release not define it) builds the single-work-item task
 * variant with Xilinx's HLS attributes; everywhere else they expand to
 * nothing, so PoCL and GPUs can run (and CI can test) the task variant too. */
#if defined(__xilinx__) || defined(FPPS_FPGA)
#define FPPS_XILINX 1
#endif
#if defined(FPPS_XILINX) && !defined(FPPS_TASK)
#define FPPS_TASK 1
#endif
#if defined(FPPS_XILINX)
#define FPPS_TASK_ATTR __attribute__((reqd_work_group_size(1, 1, 1)))
#define FPPS_PIPELINE __attribute__((xcl_pipeline_loop(1)))
#define FPPS_PARTITION __attribute__((xcl_array_partition(complete, 1)))
#else
#define FPPS_TASK_ATTR
#define FPPS_PIPELINE
#define FPPS_PARTITION
#endif
#ifndef FPPS_ROWS
#define FPPS_ROWS 8 /* source points per NDRange work-item */
#endif
#else
#define FPPS_PIPELINE
#define FPPS_PARTITION
#endif

#define FPPS_SLOTS 17 /* count, sum s (3), sum t (3), sum t s^T (9, row-major), sum d^2 */
#define FPPS_NO_INDEX 0x7fffffff

/* q = T p for the top three rows of T, row-major in m[12]; left-to-right sums. */
FPPS_FN void fpps_move(const float* m, const float* p, float* q) {
  q[0] = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
  q[1] = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
  q[2] = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11];
}

/* |a - b|^2 as FLANN's L2_Simple sums it. */
FPPS_FN float fpps_distance2(const float* a, float bx, float by, float bz) {
  const float dx = a[0] - bx, dy = a[1] - by, dz = a[2] - bz;
  return dx * dx + dy * dy + dz * dz;
}

/* Adds one correspondence to the 17 fixed-point sums. o: origin; k: scales
 * (linear, product, squared), powers of two chosen so nothing overflows. */
FPPS_FN void fpps_add(fpps_i64* acc, const float* s, const float* t, float d2, const float* o, const float* k) {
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
#define FPPS_PLANE_SLOTS 30
FPPS_FN void fpps_add_plane(fpps_i64* acc, const float* s, const float* t, const float* n, float d2, const float* k) {
  const float a = n[2] * s[1] - n[1] * s[2], b = n[0] * s[2] - n[2] * s[0], c = n[1] * s[0] - n[0] * s[1];
  const float d = n[0] * t[0] + n[1] * t[1] + n[2] * t[2] - n[0] * s[0] - n[1] * s[1] - n[2] * s[2];
  const float j[6] = {a, b, c, n[0], n[1], n[2]};
  const float w = k[3] > 0 && FPPS_ABS(d) > k[3] ? k[3] / FPPS_ABS(d) : 1.0f, wd = w * d;
  int slot = 1;
  acc[0] += 1;
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) {
      const float p = (w * j[r]) * j[q];
      acc[slot++] += FPPS_FIXED(p * k[0]);
    }
  for (int r = 0; r < 6; ++r) {
    const float p = j[r] * wd;
    acc[22 + r] += FPPS_FIXED(p * k[1]);
  }
  acc[28] += FPPS_FIXED(d2 * k[2]);
  const float dd = d * d;
  acc[29] += FPPS_FIXED(dd * k[2]);
}

/* Records the match of source point i (sorted target `at`, reported as
 * `reported`) and adds it to acc if it is an inlier: its 17 moments, or with
 * target normals (indexed by reported index, 4 floats each) its 30 plane
 * sums. */
FPPS_FN void fpps_record(fpps_i64* acc, fpps_u32 i, const float* s, int at, int reported, float d2,
                         FPPS_GLOBAL const float* tx, FPPS_GLOBAL const float* ty, FPPS_GLOBAL const float* tz,
                         const float* o, const float* k, float max_d2, FPPS_GLOBAL int* best_index,
                         FPPS_GLOBAL float* best_dist, FPPS_GLOBAL const float* normals) {
  best_index[i] = reported;
  best_dist[i] = d2;
  if (at == FPPS_NO_INDEX || !(d2 <= max_d2)) return;
  const float t[3] = {tx[at], ty[at], tz[at]};
  if (!normals) {
    fpps_add(acc, s, t, d2, o, k);
    return;
  }
  const float n[3] = {normals[4 * reported], normals[4 * reported + 1], normals[4 * reported + 2]};
  fpps_add_plane(acc, s, t, n, d2, k);
}

/* ---- Uniform grid over the target (exact search within the max distance) ----
 * Targets are sorted by cell in (z, y, x) order, stably, so the cells of one
 * row (fixed y and z) and their points are contiguous. A row is cut into
 * segments of FPPS_SEGMENT cells along x. An occupied segment has an entry
 * of two words: the first index of its run in span_start, and its first
 * cell's x plus (number of cells to its last) << 24; span_start[run + x - x0]
 * is where the points of its cells from x on start (the entry at the length
 * ends it), so any run of cells in a row is one range found by two reads. The
 * entry of segment (iy, iz, ix / FPPS_SEGMENT) sits in a dense table (at
 * (iz * dims_y + iy) * blocks + block; FPPS_NO_SEGMENT where empty) or, when
 * that would be too large, in an open-addressing hash of packed keys (at the
 * probe slot whose seg_keys entry matches). */
#define FPPS_NO_SEGMENT 0xffffffffu
#define FPPS_SEGMENT_BITS 6
#define FPPS_SEGMENT (1 << FPPS_SEGMENT_BITS)
#define FPPS_GRID_EMPTY_KEY 0xffffffffffffffffUL
#ifndef __OPENCL_C_VERSION__
constexpr fpps_u64 FPPS_GRID_EMPTY_KEY_VALUE = FPPS_GRID_EMPTY_KEY;
#endif

/* Everything the grid search reads, as one argument. */
typedef struct {
  float origin[3], cell, inv_cell;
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
 * 1 / cell and the slack; grid_dims: cells per axis and the segment hash
 * mask), and the
 * fpps_grid they make. One list for every kernel that searches the grid. */
#define FPPS_GRID_PARAMS                                                                                       \
  float4 grid_origin, float2 grid_scale, int4 grid_dims, int reach, __global const uint *restrict seg_table,   \
      __global const ulong *restrict seg_keys, __global const uint *restrict span_start,                       \
      __global const float *restrict tx, __global const float *restrict ty, __global const float *restrict tz, \
      __global const int *restrict original
#define FPPS_GRID_FROM_PARAMS                                                                                    \
  {                                                                                                              \
    {grid_origin.x, grid_origin.y, grid_origin.z}, grid_origin.w, grid_scale.x, grid_scale.y,                    \
        {grid_dims.x, grid_dims.y, grid_dims.z}, (uint)grid_dims.w, seg_table, seg_keys, span_start, tx, ty, tz, \
        original                                                                                                 \
  }
#endif

/* Cell coordinate along one axis, clamped so far-away points stay representable
 * (any value outside [0, dims) has no cell). */
FPPS_FN int fpps_cell_coord(float x, float origin, float inv_cell) {
  float v = (x - origin) * inv_cell;
  v = v >= -2.0f ? v : -2.0f; /* selects, not branches: NaN too gives -2 */
  v = v < 4194304.0f ? v : 4194304.0f;
  const int i = (int)v; /* toward zero; floor is one less for negative non-integers */
  return (float)i > v ? i - 1 : i;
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
  const int x0 = (int)(packed & 0xffffffu), len = (int)(packed >> 24);
  const int i0 = x_lo - x0 < 0 ? 0 : (x_lo - x0 > len ? len : x_lo - x0);
  const int i1 = x_hi + 1 - x0 < 0 ? 0 : (x_hi + 1 - x0 > len ? len : x_hi + 1 - x0);
  *begin = g->span_start[run + (fpps_u32)i0];
  *end = g->span_start[run + (fpps_u32)i1];
}

/* The bits of a non-negative float, which order as the floats do, and back. */
#ifdef __OPENCL_C_VERSION__
#define FPPS_FLOAT_BITS(v) as_uint(v)
#define FPPS_BITS_FLOAT(u) as_float(u)
#else
template <typename To, typename From>
inline To fpps_bit_cast(From v) {
  To u;
  __builtin_memcpy(&u, &v, sizeof u);
  return u;
}
#define FPPS_FLOAT_BITS(v) fpps_bit_cast<fpps_u32>(v)
#define FPPS_BITS_FLOAT(u) fpps_bit_cast<float>(u)
#endif

/* The nearest target to s among the points [begin, end), folded into *best
 * (ties to the lowest original index): one pass keeping the least key
 * (distance bits, original index), which orders exactly as (distance, index),
 * then, only when that beats the best so far, where its point lies. */
FPPS_FN void fpps_scan_span(const float* s, const fpps_grid* g, fpps_u32 begin, fpps_u32 end, int* best, float* best_d2,
                            int* best_original) {
  FPPS_GLOBAL const float* rx = g->tx + begin;
  FPPS_GLOBAL const float* ry = g->ty + begin;
  FPPS_GLOBAL const float* rz = g->tz + begin;
  FPPS_GLOBAL const int* ro = g->original + begin;
  const float sx = s[0], sy = s[1], sz = s[2];
  const int count = (int)(end - begin);
  fpps_u64 least = ((fpps_u64)FPPS_FLOAT_BITS(*best_d2) << 32) | (fpps_u32)*best_original;
  const fpps_u64 before = least;
  for (int j = 0; j < count; ++j) {
    const float dx = sx - rx[j], dy = sy - ry[j], dz = sz - rz[j];
    const float d = dx * dx + dy * dy + dz * dz; /* as fpps_distance2 */
    const fpps_u64 key = ((fpps_u64)FPPS_FLOAT_BITS(d) << 32) | (fpps_u32)ro[j];
    least = key < least ? key : least;
  }
  if (least == before) return;
  const int omin = (int)(least & 0xffffffffu);
  int at = 0;
  while (ro[at] != omin) ++at;
  *best_d2 = fpps_distance2(s, rx[at], ry[at], rz[at]);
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
  *x0 = fpps_clamp(fpps_cell_coord(s[0] - w, g->origin[0], g->inv_cell), c[0] - reach, c[0]);
  *x1 = fpps_clamp(fpps_cell_coord(s[0] + w, g->origin[0], g->inv_cell), c[0], c[0] + reach);
  if (*x0 < 0) *x0 = 0;
  return *x1 >= 0 && *x0 < g->dims[0];
}

/* s's cell c, and its distances lo and hi to the cell's lower and upper faces. */
FPPS_FN void fpps_locate(const float* s, const fpps_grid* g, int* c, float* lo, float* hi) {
  for (int a = 0; a < 3; ++a) {
    c[a] = fpps_cell_coord(s[a], g->origin[a], g->inv_cell);
    lo[a] = s[a] - (g->origin[a] + (float)c[a] * g->cell);
    hi[a] = (g->origin[a] + (float)(c[a] + 1) * g->cell) - s[a];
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

/* The normal of p (xyz, then w = 1) from its neighbours within sqrt(r2) in
 * grid g (whose cells, times reach, span the radius): PCL's convention, the
 * smallest principal direction, turned towards the viewpoint. Fewer than
 * min_neighbors neighbours, or collinear ones (the middle eigenvalue ~0 next
 * to the largest), give no normal: a zero vector and w = 0. */
#define FPPS_LANES 8 /* the grid pads its coordinate arrays by this many */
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

#endif /* FPPS_COMMON_H */
