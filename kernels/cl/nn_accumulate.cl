/* The paper's point-cloud processing kernel, fused: transform each source
 * point by the current T, find its exact nearest target point by brute force
 * (ties to the lowest target index), and accumulate the moments of the
 * inliers (d^2 <= max_d2) as 64-bit fixed-point sums.
 *
 * One source for every device. The structure is chosen by macros:
 *   default          NDRange: each work-item takes FPPS_ROWS source points and
 *                    scans the target 16 points at a time as float16 vectors;
 *                    it writes its own 17 partial sums (no barriers, no
 *                    __local: both are slow on CPU OpenCL).
 *   FPPS_TASK        a single-work-item task shaped for HLS (Alveo): FPPS_PE
 *                    source points held in registers, the target streamed past
 *                    them once per tile (the paper's PE array), one set of sums.
 * Under __xilinx__ (v++) the task gets the Xilinx pipelining attributes;
 * elsewhere they expand to nothing, so PoCL runs the task variant too.
 *
 * Arithmetic mirrors include/fpps/transform_point.h and
 * src/backend/fixed_point_moments.cpp expression for expression, with
 * contraction off, so every backend produces bit-identical sums. */
#pragma OPENCL FP_CONTRACT OFF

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
#define FPPS_ROWS 8
#endif
#ifndef FPPS_PE
#define FPPS_PE 16
#endif
#define FPPS_SLOTS 17
#define FPPS_NO_INDEX 0x7fffffff

/* s = T p, rows r0..r2 of T: the same sum order as the host. */
inline float3 fpps_move(float4 r0, float4 r1, float4 r2, float4 p) {
  return (float3)(r0.x * p.x + r0.y * p.y + r0.z * p.z + r0.w, r1.x * p.x + r1.y * p.y + r1.z * p.z + r1.w,
                  r2.x * p.x + r2.y * p.y + r2.z * p.z + r2.w);
}

/* Rounds v to the nearest integer (ties to even), as the host does. */
inline long fpps_fixed(float v) { return convert_long_sat_rte(v); }

/* k = (linear, product, squared, max_d2) scales; slots as MomentSlot. */
inline void fpps_add(long* acc, float3 s, float3 t, float d2, float4 o, float4 k) {
  const float sc[3] = {s.x - o.x, s.y - o.y, s.z - o.z};
  const float tc[3] = {t.x - o.x, t.y - o.y, t.z - o.z};
  acc[0] += 1;
  for (int i = 0; i < 3; ++i) {
    acc[1 + i] += fpps_fixed(sc[i] * k.x);
    acc[4 + i] += fpps_fixed(tc[i] * k.x);
    for (int j = 0; j < 3; ++j) {
      const float p = tc[i] * sc[j];
      acc[7 + 3 * i + j] += fpps_fixed(p * k.y);
    }
  }
  acc[16] += fpps_fixed(d2 * k.z);
}

/* Records the match of source point i and adds it if it is an inlier. */
inline void fpps_finish(long* acc, uint i, float3 s, int best, float best_d2, __global const float* tx,
                        __global const float* ty, __global const float* tz, float4 o, float4 k,
                        __global int* best_index, __global float* best_dist) {
  best_index[i] = best;
  best_dist[i] = best_d2;
  if (best != FPPS_NO_INDEX && best_d2 <= k.w) fpps_add(acc, s, (float3)(tx[best], ty[best], tz[best]), best_d2, o, k);
}

#ifndef FPPS_TASK

__kernel void nn_accumulate(__global const float4* restrict source, uint n_source, __global const float* restrict tx,
                            __global const float* restrict ty, __global const float* restrict tz, uint n_blocks,
                            float4 r0, float4 r1, float4 r2, float4 origin, float4 scales,
                            __global long* restrict partials, __global int* restrict best_index,
                            __global float* restrict best_dist) {
  const uint item = get_global_id(0), first = item * FPPS_ROWS;
  if (first >= n_source) return; /* padding work-items of the last group */
  float sx[FPPS_ROWS], sy[FPPS_ROWS], sz[FPPS_ROWS];
  float16 bd[FPPS_ROWS];
  int16 bi[FPPS_ROWS];
  for (int r = 0; r < FPPS_ROWS; ++r) {
    const uint i = min(first + r, n_source - 1); /* rows past the end repeat the last point, unused */
    const float3 s = fpps_move(r0, r1, r2, source[i]);
    sx[r] = s.x;
    sy[r] = s.y;
    sz[r] = s.z;
    bd[r] = (float16)(INFINITY);
    bi[r] = (int16)(FPPS_NO_INDEX);
  }
  const int16 lane = (int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (uint b = 0; b < n_blocks; ++b) {
    const float16 X = vload16(b, tx), Y = vload16(b, ty), Z = vload16(b, tz);
    const int16 index = lane + (int)(16 * b);
#pragma unroll /* keep every row's best distance and index in registers */
    for (int r = 0; r < FPPS_ROWS; ++r) {
      const float16 dx = X - sx[r], dy = Y - sy[r], dz = Z - sz[r];
      const float16 d = dx * dx + dy * dy + dz * dz;
      const int16 closer = d < bd[r]; /* strict: each lane keeps its lowest index */
      bd[r] = select(bd[r], d, closer);
      bi[r] = select(bi[r], index, closer);
    }
  }
  long acc[FPPS_SLOTS];
  for (int k = 0; k < FPPS_SLOTS; ++k) acc[k] = 0;
  for (int r = 0; r < FPPS_ROWS; ++r) {
    if (first + r >= n_source) break;
    float d[16];
    int idx[16];
    vstore16(bd[r], 0, d);
    vstore16(bi[r], 0, idx);
    float best_d2 = d[0];
    int best = idx[0];
    for (int l = 1; l < 16; ++l)
      if (d[l] < best_d2 || (d[l] == best_d2 && idx[l] < best)) {
        best_d2 = d[l];
        best = idx[l];
      }
    fpps_finish(acc, first + r, (float3)(sx[r], sy[r], sz[r]), best, best_d2, tx, ty, tz, origin, scales, best_index,
                best_dist);
  }
  for (int k = 0; k < FPPS_SLOTS; ++k) partials[item * FPPS_SLOTS + k] = acc[k];
}

#else /* FPPS_TASK */

__kernel FPPS_TASK_ATTR void nn_accumulate(__global const float4* restrict source, uint n_source,
                                           __global const float* restrict tx, __global const float* restrict ty,
                                           __global const float* restrict tz, uint n_blocks, float4 r0, float4 r1,
                                           float4 r2, float4 origin, float4 scales, __global long* restrict partials,
                                           __global int* restrict best_index, __global float* restrict best_dist) {
  const uint n_target = 16 * n_blocks;
  long acc[FPPS_SLOTS] FPPS_PARTITION;
  for (int k = 0; k < FPPS_SLOTS; ++k) acc[k] = 0;
  for (uint base = 0; base < n_source; base += FPPS_PE) {
    float qx[FPPS_PE] FPPS_PARTITION, qy[FPPS_PE] FPPS_PARTITION, qz[FPPS_PE] FPPS_PARTITION;
    float bd[FPPS_PE] FPPS_PARTITION;
    int bi[FPPS_PE] FPPS_PARTITION;
    for (int p = 0; p < FPPS_PE; ++p) { /* burst-read and transform a tile */
      const float3 s = fpps_move(r0, r1, r2, source[min(base + p, n_source - 1)]);
      qx[p] = s.x;
      qy[p] = s.y;
      qz[p] = s.z;
      bd[p] = INFINITY;
      bi[p] = FPPS_NO_INDEX;
    }
    FPPS_PIPELINE
    for (uint j = 0; j < n_target; ++j) { /* the target streams past the PE array */
      const float x = tx[j], y = ty[j], z = tz[j];
      for (int p = 0; p < FPPS_PE; ++p) {
        const float dx = x - qx[p], dy = y - qy[p], dz = z - qz[p];
        const float d = dx * dx + dy * dy + dz * dz;
        if (d < bd[p]) {
          bd[p] = d;
          bi[p] = (int)j;
        }
      }
    }
    for (int p = 0; p < FPPS_PE; ++p)
      if (base + p < n_source)
        fpps_finish(acc, base + p, (float3)(qx[p], qy[p], qz[p]), bi[p], bd[p], tx, ty, tz, origin, scales,
                    best_index, best_dist);
  }
  for (int k = 0; k < FPPS_SLOTS; ++k) partials[k] = acc[k];
}

#endif
