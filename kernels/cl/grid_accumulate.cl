/* Exact grid search, fused like nn_accumulate.cl: transform each source point,
 * find its nearest target within the max distance among the grid cells around
 * it (fpps_grid_nearest: the same correspondences as brute force, ties to the
 * lowest original index), and accumulate the inliers: their 17 fixed-point
 * moments (point-to-point, FPPS_COST_MOMENTS), or the 30 sums of the
 * point-to-plane linear system (FPPS_COST_PLANE, fpps_add_plane).
 *   default     NDRange: FPPS_ROWS source points per work-item, own partials.
 *   FPPS_TASK   single-work-item task for HLS: one loop over all sources.
 * Each work-item starts from its point's previous match (`hints`, a sorted
 * target index), an upper bound that prunes cells without changing results,
 * and, given per-point match caches (fpps_match_cache.h; null: none), asks
 * its cache first: while ICP's steps are small it certifies most answers. */
#pragma OPENCL FP_CONTRACT OFF
#include "fpps_match_cache.h"
#include "fpps_moments.h"

/* r0..r2: the transform's top rows; origin and scales (xyz; w: the max
 * squared distance) of the sums; cost: the pass (FPPS_COST_*); normals: 4
 * floats per target point (by original index) for point-to-plane (unread
 * otherwise); huber: its robust threshold (0: none). Partials are 17 or 30
 * sums per work-item. */
__kernel FPPS_TASK_ATTR void grid_accumulate(__global const float4* restrict source, uint n_source, FPPS_GRID_PARAMS,
                                             float4 r0, float4 r1, float4 r2, float4 origin, float4 scales,
                                             uint cost, __global const float* restrict normals, float huber,
                                             __global long* restrict partials, __global int* restrict hints,
                                             __global float* restrict cache_f, __global int* restrict cache_i,
                                             __global int* restrict best_index, __global float* restrict best_dist) {
  const float m[12] = {r0.x, r0.y, r0.z, r0.w, r1.x, r1.y, r1.z, r1.w, r2.x, r2.y, r2.z, r2.w};
  const float o[3] = {origin.x, origin.y, origin.z}, k[4] = {scales.x, scales.y, scales.z, huber};
  const fpps_grid g = FPPS_GRID_FROM_PARAMS;
  const int slots = cost == FPPS_COST_PLANE ? FPPS_PLANE_SLOTS : FPPS_SLOTS;
#ifdef FPPS_TASK
  const uint item = 0, first = 0, last = n_source;
#else
  const uint item = get_global_id(0), first = item * FPPS_ROWS;
  if (first >= n_source) return; /* padding work-items of the last group */
  const uint last = min(first + FPPS_ROWS, n_source);
#endif
  fpps_i64 acc[FPPS_PLANE_SLOTS];
  for (int j = 0; j < FPPS_PLANE_SLOTS; ++j) acc[j] = 0;
  for (uint i = first; i < last; ++i) {
    const float4 p = source[i];
    const float pp[3] = {p.x, p.y, p.z};
    float s[3];
    fpps_move(m, pp, s);
    int best;
    float d2;
    if (cache_f)
      fpps_cached_nearest(s, &g, reach, scales.w, hints[i], cache_f + FPPS_CACHE_FLOATS * i,
                          cache_i + FPPS_CACHE_INTS * i, &best, &d2, 0);
    else
      fpps_grid_nearest(s, &g, reach, scales.w, hints[i], &best, &d2, 0);
    hints[i] = best;
    fpps_record(acc, i, s, best, best == FPPS_NO_INDEX ? best : original[best], d2, tx, ty, tz, o, k, scales.w,
                best_index, best_dist, (int)cost, normals);
  }
  for (int j = 0; j < slots; ++j) partials[item * slots + j] = acc[j];
}
