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
#define FPPS_FIXED(v) convert_long_sat_rte(v)
#define FPPS_FLOOR(v) floor(v)
typedef long fpps_i64;
typedef uint fpps_u32;
typedef ulong fpps_u64;
#else
#define FPPS_GLOBAL
#define FPPS_FN inline
#define FPPS_FIXED(v) static_cast<fpps_i64>(std::nearbyint(v)) /* bounds guarantee no overflow */
#define FPPS_FLOOR(v) std::floor(v)
typedef std::int64_t fpps_i64;
typedef std::uint32_t fpps_u32;
typedef std::uint64_t fpps_u64;
#endif

#ifdef __OPENCL_C_VERSION__
/* Kernel structure: v++ (__xilinx__) builds the single-work-item task
 * variant with Xilinx's HLS attributes; everywhere else they expand to
 * nothing, so PoCL and GPUs can run (and CI can test) the task variant too. */
#if defined(__xilinx__) && !defined(FPPS_TASK)
#define FPPS_TASK 1
#endif
#if defined(__xilinx__)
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
 * of sum j j^T (21, row-major), sum j d (6), sum |t - s|^2, sum d^2. A zero
 * normal (a neighbourhood too degenerate to have one) adds nothing but the
 * count and distance, as PCL skips NaN normals in its estimate. */
#define FPPS_PLANE_SLOTS 30
FPPS_FN void fpps_add_plane(fpps_i64* acc, const float* s, const float* t, const float* n, float d2, const float* k) {
  const float a = n[2] * s[1] - n[1] * s[2], b = n[0] * s[2] - n[2] * s[0], c = n[1] * s[0] - n[0] * s[1];
  const float d = n[0] * t[0] + n[1] * t[1] + n[2] * t[2] - n[0] * s[0] - n[1] * s[1] - n[2] * s[2];
  const float j[6] = {a, b, c, n[0], n[1], n[2]};
  int slot = 1;
  acc[0] += 1;
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) {
      const float p = j[r] * j[q];
      acc[slot++] += FPPS_FIXED(p * k[0]);
    }
  for (int r = 0; r < 6; ++r) {
    const float p = j[r] * d;
    acc[22 + r] += FPPS_FIXED(p * k[1]);
  }
  acc[28] += FPPS_FIXED(d2 * k[2]);
  const float dd = d * d;
  acc[29] += FPPS_FIXED(dd * k[2]);
}

/* Records the match of source point i (sorted target `at`, reported as
 * `reported`) and adds it to acc if it is an inlier. */
FPPS_FN void fpps_record(fpps_i64* acc, fpps_u32 i, const float* s, int at, int reported, float d2,
                         FPPS_GLOBAL const float* tx, FPPS_GLOBAL const float* ty, FPPS_GLOBAL const float* tz,
                         const float* o, const float* k, float max_d2, FPPS_GLOBAL int* best_index,
                         FPPS_GLOBAL float* best_dist) {
  best_index[i] = reported;
  best_dist[i] = d2;
  if (at != FPPS_NO_INDEX && d2 <= max_d2) {
    const float t[3] = {tx[at], ty[at], tz[at]};
    fpps_add(acc, s, t, d2, o, k);
  }
}

/* ---- Uniform grid over the target (exact search within the max distance) ----
 * Targets are sorted by cell; occupied cell c holds sorted points
 * [cell_begin[c], cell_begin[c + 1]). A cell (ix, iy, iz) is found through a
 * dense table over the bounding box (lookup[linear] = c or -1) or, when the box
 * is too large, an open-addressing hash of 63-bit packed keys (lookup holds c
 * at the probe slot whose keys entry matches). */
#define FPPS_GRID_EMPTY_KEY 0xffffffffffffffffUL
#ifndef __OPENCL_C_VERSION__
constexpr fpps_u64 FPPS_GRID_EMPTY_KEY_VALUE = FPPS_GRID_EMPTY_KEY;
#endif

/* Cell coordinate along one axis, clamped so far-away points stay representable
 * (any value outside [0, dims) has no cell). */
FPPS_FN int fpps_cell_coord(float x, float origin, float inv_cell) {
  const float v = FPPS_FLOOR((x - origin) * inv_cell);
  return v < -2.0f ? -2 : (v > 4194304.0f ? 4194304 : (int)v);
}

FPPS_FN fpps_u64 fpps_cell_key(int ix, int iy, int iz) {
  return ((fpps_u64)(fpps_u32)ix << 42) | ((fpps_u64)(fpps_u32)iy << 21) | (fpps_u64)(fpps_u32)iz;
}

FPPS_FN fpps_u32 fpps_hash(fpps_u64 key) {
  key ^= key >> 31;
  key *= 0x7fb5d329728ea185UL;
  key ^= key >> 27;
  return (fpps_u32)key;
}

/* The occupied-cell number of (ix, iy, iz), or -1. dims: cells per axis;
 * hash_mask: 0 for the dense table, else table size - 1. */
FPPS_FN int fpps_find_cell(int ix, int iy, int iz, const int* dims, fpps_u32 hash_mask, FPPS_GLOBAL const int* lookup,
                           FPPS_GLOBAL const fpps_u64* keys) {
  if (ix < 0 || iy < 0 || iz < 0 || ix >= dims[0] || iy >= dims[1] || iz >= dims[2]) return -1;
  if (hash_mask == 0) return lookup[((fpps_u64)iz * (fpps_u64)dims[1] + (fpps_u64)iy) * (fpps_u64)dims[0] + (fpps_u64)ix];
  const fpps_u64 key = fpps_cell_key(ix, iy, iz);
  for (fpps_u32 slot = fpps_hash(key) & hash_mask;; slot = (slot + 1) & hash_mask) {
    if (keys[slot] == key) return lookup[slot];
    if (keys[slot] == FPPS_GRID_EMPTY_KEY) return -1;
  }
}

#ifdef __OPENCL_C_VERSION__
#define FPPS_SIMD_MIN
#else
#define FPPS_SIMD_MIN _Pragma("omp simd reduction(min : dmin)")
#endif

/* The nearest target to s among the cells within `reach` cells of s's own
 * cell ((2 reach + 1)^3 cells), ties to the lowest original index. With
 * reach * cell a little larger than the max distance this is exact for every
 * target within the max distance. The own cell is searched first; a cell
 * whose box is farther than the best so far (or than max_d2) is skipped; a
 * cell is scanned for its minimum first (a vectorisable loop) and searched for
 * the index only when that minimum can win. `hint` (a sorted target index or
 * FPPS_NO_INDEX), typically the previous iteration's match, gives an upper
 * bound that prunes from the start; any hint leaves the result unchanged.
 * `scanned`, when not null, accumulates the candidates examined. */
FPPS_FN void fpps_grid_nearest(const float* s, const float* origin, float cell, float inv_cell, int reach,
                               const int* dims, fpps_u32 hash_mask, FPPS_GLOBAL const int* lookup,
                               FPPS_GLOBAL const fpps_u64* keys, FPPS_GLOBAL const fpps_u32* cell_begin,
                               FPPS_GLOBAL const float* tx, FPPS_GLOBAL const float* ty, FPPS_GLOBAL const float* tz,
                               FPPS_GLOBAL const int* original, float max_d2, int hint, int* best,
                               float* best_d2, fpps_u32* scanned) {
  int c[3];
  float lo[3], hi[3]; /* distance from s to its own cell's lower and upper faces */
  for (int a = 0; a < 3; ++a) {
    c[a] = fpps_cell_coord(s[a], origin[a], inv_cell);
    lo[a] = s[a] - (origin[a] + (float)c[a] * cell);
    hi[a] = (origin[a] + (float)(c[a] + 1) * cell) - s[a];
  }
  *best = FPPS_NO_INDEX;
  *best_d2 = hint == FPPS_NO_INDEX ? INFINITY : fpps_distance2(s, tx[hint], ty[hint], tz[hint]);
  int best_original = FPPS_NO_INDEX;
  /* Shell k holds the cells k steps away (Chebyshev) from the query's own
   * cell; every point in it is at least (k - 1) cells away, so once the best
   * is nearer than that no farther shell can win, nor tie. Bounds are
   * loosened by an eighth of a cell: float round-off can place a point that
   * far outside the cell it was sorted into (the grid keeps cells >= 1e-6 of
   * the extent), and a bound must never exceed a true distance. */
  const float slack = 0.125f * cell;
  for (int k = 0; k <= reach; ++k) {
    const float reach_k = (float)(k - 1) * cell - 2 * slack;
    if (k > 1 && reach_k > 0 && (reach_k * reach_k > *best_d2 || reach_k * reach_k > max_d2)) break;
    for (int oz = -k; oz <= k; ++oz)
      for (int oy = -k; oy <= k; ++oy)
        for (int ox = -k; ox <= k; ++ox) {
          const int o[3] = {ox, oy, oz};
          const int ring = (ox < 0 ? -ox : ox) > (oy < 0 ? -oy : oy) ? (ox < 0 ? -ox : ox) : (oy < 0 ? -oy : oy);
          if ((ring > (oz < 0 ? -oz : oz) ? ring : (oz < 0 ? -oz : oz)) != k) continue; /* not on this shell */
          float bound = 0;
          for (int a = 0; a < 3; ++a) {
            const float gap = (o[a] < 0 ? lo[a] + (float)(-o[a] - 1) * cell
                                        : (o[a] > 0 ? hi[a] + (float)(o[a] - 1) * cell : 0.0f)) - slack;
            bound += gap > 0 ? gap * gap : 0.0f;
          }
          if (bound > max_d2 || bound > *best_d2) continue;
          const int id = fpps_find_cell(c[0] + ox, c[1] + oy, c[2] + oz, dims, hash_mask, lookup, keys);
          if (id < 0) continue;
          const fpps_u32 begin = cell_begin[id], end = cell_begin[id + 1];
          if (scanned) *scanned += end - begin; /* statistics: candidates examined */
          float dmin = INFINITY;
          FPPS_SIMD_MIN
          for (fpps_u32 j = begin; j < end; ++j) {
            const float d = fpps_distance2(s, tx[j], ty[j], tz[j]);
            dmin = d < dmin ? d : dmin;
          }
          if (dmin > *best_d2) continue;
          for (fpps_u32 j = begin; j < end; ++j) /* sorted by original index within a cell: the first is the lowest */
            if (fpps_distance2(s, tx[j], ty[j], tz[j]) == dmin) {
              if (dmin < *best_d2 || original[j] < best_original) { /* the hint's own distance ties: take it */
                *best_d2 = dmin;
                *best = (int)j;
                best_original = original[j];
              }
              break;
            }
        }
  }
}

#endif /* FPPS_COMMON_H */
