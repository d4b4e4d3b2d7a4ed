/* The paper's NN searcher as one function in the C subset shared by OpenCL C
 * and C++: FPPS_PE transformed source points held in registers (the PE
 * array), the target streamed past them one point per cycle (each PE keeps
 * its running minimum: the MIN blocks), then the comparison and the result
 * accumulator for the tile. The OpenCL task kernel (nn_accumulate.cl with
 * FPPS_TASK, which v++ builds for Alveo) and the Vitis HLS C++ top function
 * (kernels/hls/nn_accumulate_hls.cpp, for Vitis 2023.2+) both call it, so the
 * FPGA's logic is the one PoCL and the host tests run. */
#ifndef FPPS_PE_ARRAY_H
#define FPPS_PE_ARRAY_H
#include "fpps_moments.h"

#ifndef FPPS_PE
#define FPPS_PE 16 /* the array's width: source points per pass over the target */
#endif
#ifndef FPPS_MAX_TILES_HINT
#define FPPS_MAX_TILES_HINT 8192 /* trip-count hints, for HLS's reports only */
#endif
#ifndef FPPS_MAX_TARGET_HINT
#define FPPS_MAX_TARGET_HINT 131072
#endif

/* d < best for squared distances (never negative, possibly +inf): their
 * bits order as unsigned integers do (FPPS_FLOAT_BITS), and an integer
 * compare closes the stream loop's carried dependence at II = 1 where a float
 * compare may not at 300 MHz. */
#define FPPS_NEARER(d, best) (FPPS_FLOAT_BITS(d) < FPPS_FLOAT_BITS(best))

/* source: x y z w per point; tx/ty/tz: n_target coordinates (padding at
 * +inf allowed); m: 12 floats of T; o, k: origin and fixed-point scales;
 * partials: the 17 sums. Ties go to the lowest target index. */
FPPS_FN void fpps_pe_array_nn(FPPS_GLOBAL const float* source, fpps_u32 n_source, FPPS_GLOBAL const float* tx,
                              FPPS_GLOBAL const float* ty, FPPS_GLOBAL const float* tz, fpps_u32 n_target,
                              const float* m, const float* o, const float* k, float max_d2,
                              FPPS_GLOBAL fpps_i64* partials, FPPS_GLOBAL int* best_index,
                              FPPS_GLOBAL float* best_dist) {
  fpps_i64 acc[FPPS_SLOTS] FPPS_PARTITION;
  FPPS_HLS(ARRAY_PARTITION variable = acc complete)
  for (int j = 0; j < FPPS_SLOTS; ++j) acc[j] = 0;
  for (fpps_u32 base = 0; base < n_source; base += FPPS_PE) {
    FPPS_HLS(LOOP_TRIPCOUNT min = 1 max = FPPS_MAX_TILES_HINT)
    float q[FPPS_PE][3] FPPS_PARTITION;
    float bd[FPPS_PE] FPPS_PARTITION;
    int bi[FPPS_PE] FPPS_PARTITION;
    FPPS_HLS(ARRAY_PARTITION variable = q complete dim = 0)
    FPPS_HLS(ARRAY_PARTITION variable = bd complete)
    FPPS_HLS(ARRAY_PARTITION variable = bi complete)
    /* Burst-read and transform a tile, one point per cycle: pipelined, not
     * unrolled (v++ unrolls short loops by default: FPPS_PE copies of the
     * transform). */
    FPPS_PIPELINE
    for (int p = 0; p < FPPS_PE; ++p) {
      FPPS_HLS(PIPELINE II = 1)
      const fpps_u32 i = base + (fpps_u32)p < n_source ? base + (fpps_u32)p : n_source - 1;
      const float pp[3] = {source[4 * i], source[4 * i + 1], source[4 * i + 2]};
      fpps_move(m, pp, q[p]);
      bd[p] = INFINITY;
      bi[p] = FPPS_NO_INDEX;
    }
    /* The target streams past the PE array along a register chain, one stage
     * per PE: at step j PE p compares target point j - p, so a coordinate
     * reaches one PE a cycle instead of fanning out to all of them (what
     * keeps a wide array from its clock). Each PE still sees every point in
     * index order: the same minimum, ties to the lowest index. */
    float cx[FPPS_PE] FPPS_PARTITION;
    float cy[FPPS_PE] FPPS_PARTITION;
    float cz[FPPS_PE] FPPS_PARTITION;
    int cj[FPPS_PE] FPPS_PARTITION;
    FPPS_HLS(ARRAY_PARTITION variable = cx complete)
    FPPS_HLS(ARRAY_PARTITION variable = cy complete)
    FPPS_HLS(ARRAY_PARTITION variable = cz complete)
    FPPS_HLS(ARRAY_PARTITION variable = cj complete)
    for (int p = 0; p < FPPS_PE; ++p) {
      FPPS_HLS(UNROLL)
      cx[p] = cy[p] = cz[p] = 0.0f;
      cj[p] = FPPS_NO_INDEX;
    }
    FPPS_PIPELINE
    for (fpps_u32 j = 0; j < n_target + (fpps_u32)(FPPS_PE - 1); ++j) {
      FPPS_HLS(PIPELINE II = 1)
      FPPS_HLS(LOOP_TRIPCOUNT min = 16 max = FPPS_MAX_TARGET_HINT)
      for (int p = FPPS_PE - 1; p > 0; --p) {
        FPPS_HLS(UNROLL)
        cx[p] = cx[p - 1];
        cy[p] = cy[p - 1];
        cz[p] = cz[p - 1];
        cj[p] = cj[p - 1];
      }
      const int fresh = j < n_target; /* the chain drains for FPPS_PE - 1 steps after the last point */
      cx[0] = fresh ? tx[j] : 0.0f;
      cy[0] = fresh ? ty[j] : 0.0f;
      cz[0] = fresh ? tz[j] : 0.0f;
      cj[0] = fresh ? (int)j : FPPS_NO_INDEX;
      for (int p = 0; p < FPPS_PE; ++p) {
        FPPS_HLS(UNROLL)
        const float d = fpps_distance2(q[p], cx[p], cy[p], cz[p]);
        if (cj[p] != FPPS_NO_INDEX && FPPS_NEARER(d, bd[p])) {
          bd[p] = d;
          bi[p] = cj[p];
        }
      }
    }
    /* Record and accumulate the tile: pipelined too (its 64-bit sums carry
     * from point to point, so the achieved II is the adder's latency). */
    FPPS_PIPELINE
    for (int p = 0; p < FPPS_PE && base + (fpps_u32)p < n_source; ++p) {
      FPPS_HLS(PIPELINE)
      fpps_record_point(acc, base + (fpps_u32)p, q[p], bi[p], bi[p], bd[p], tx, ty, tz, o, k, max_d2, best_index,
                        best_dist);
    }
  }
  for (int j = 0; j < FPPS_SLOTS; ++j) partials[j] = acc[j];
}

#endif /* FPPS_PE_ARRAY_H */
