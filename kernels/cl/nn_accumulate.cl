/* The paper's point-cloud processing kernel, fused: transform each source
 * point by the current T, find its exact nearest target point by brute force
 * (ties to the lowest target index), and accumulate the moments of the
 * inliers (d^2 <= max_d2) as 64-bit fixed-point sums.
 *
 * One source for every device. The structure is chosen by macros:
 *   default     NDRange: each work-item takes FPPS_ROWS source points and scans
 *               the target 16 points at a time as float16 vectors; it writes
 *               its own 17 partial sums (no barriers, no __local: both are slow
 *               on CPU OpenCL).
 *   FPPS_TASK   a single-work-item task shaped for HLS (Alveo): FPPS_PE source
 *               points held in registers, the target streamed past them once
 *               per tile (the paper's PE array), one set of sums.
 * Under v++ (__xilinx__, or FPPS_FPGA as the build passes) the task gets the Xilinx attributes; elsewhere they
 * expand to nothing, so PoCL runs and tests the task variant too.
 * The arithmetic is fpps_common.h's, which the host compiles too: with
 * contraction off, every backend produces bit-identical sums. */
#pragma OPENCL FP_CONTRACT OFF
#include "fpps_common.h"
#include "fpps_pe_array.h"

/* The per-iteration arguments, unpacked into the arrays fpps_common.h takes. */
#define FPPS_UNPACK_ARGS                                                                        \
  const float m[12] = {r0.x, r0.y, r0.z, r0.w, r1.x, r1.y, r1.z, r1.w, r2.x, r2.y, r2.z, r2.w}; \
  const float o[3] = {origin.x, origin.y, origin.z}, k[3] = {scales.x, scales.y, scales.z};     \
  const float max_d2 = scales.w

#define FPPS_ARGS                                                                                                   \
  __global const float *restrict source, uint n_source, __global const float *restrict tx,                          \
      __global const float *restrict ty, __global const float *restrict tz, uint n_blocks, float4 r0, float4 r1,    \
      float4 r2, float4 origin, float4 scales, __global long *restrict partials, __global int *restrict best_index, \
      __global float *restrict best_dist

#ifndef FPPS_TASK

__kernel void nn_accumulate(FPPS_ARGS) {
  const uint item = get_global_id(0), first = item * FPPS_ROWS;
  if (first >= n_source) return; /* padding work-items of the last group */
  FPPS_UNPACK_ARGS;
  float s[FPPS_ROWS][3];
  float16 bd[FPPS_ROWS];
  int16 bi[FPPS_ROWS];
  for (int r = 0; r < FPPS_ROWS; ++r) {
    const float4 p = vload4(min(first + r, n_source - 1), source); /* rows past the end are unused */
    const float pp[3] = {p.x, p.y, p.z};
    fpps_move(m, pp, s[r]);
    bd[r] = (float16)(INFINITY);
    bi[r] = (int16)(FPPS_NO_INDEX);
  }
  const int16 lane = (int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (uint b = 0; b < n_blocks; ++b) {
    const float16 X = vload16(b, tx), Y = vload16(b, ty), Z = vload16(b, tz);
    const int16 index = lane + (int)(16 * b);
#pragma unroll /* keep every row's best distance and index in registers */
    for (int r = 0; r < FPPS_ROWS; ++r) {
      /* fpps_distance2's arithmetic, 16 targets at once */
      const float16 dx = s[r][0] - X, dy = s[r][1] - Y, dz = s[r][2] - Z;
      const float16 d = dx * dx + dy * dy + dz * dz;
      const int16 closer = d < bd[r]; /* strict: each lane keeps its lowest index */
      bd[r] = select(bd[r], d, closer);
      bi[r] = select(bi[r], index, closer);
    }
  }
  fpps_i64 acc[FPPS_SLOTS];
  for (int j = 0; j < FPPS_SLOTS; ++j) acc[j] = 0;
  for (int r = 0; r < FPPS_ROWS && first + r < n_source; ++r) {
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
    fpps_record_point(acc, first + r, s[r], best, best, best_d2, tx, ty, tz, o, k, max_d2, best_index, best_dist);
  }
  for (int j = 0; j < FPPS_SLOTS; ++j) partials[item * FPPS_SLOTS + j] = acc[j];
}

#else /* FPPS_TASK: the PE array of fpps_pe_array.h, one work-item */

__kernel FPPS_TASK_ATTR void nn_accumulate(FPPS_ARGS) {
  FPPS_UNPACK_ARGS;
  fpps_pe_array_nn(source, n_source, tx, ty, tz, 16 * n_blocks, m, o, k, max_d2, partials, best_index, best_dist);
}

#endif
