// nn_accumulate as a Vitis HLS C++ top function, for Vitis 2023.2 and later,
// which no longer compile OpenCL C kernels:
//   v++ -c -t hw --platform xilinx_u50_gen3x16_xdma_5_202210_1 -k nn_accumulate (continued:)
//       -I kernels/cl -I kernels/hls -D FPPS_PE=16 -o nn_accumulate.xo kernels/hls/nn_accumulate_hls.cpp
// Same arguments, in the same order, as the OpenCL kernel (float4 arguments
// become fpps_float4 structs passed by value: scalars, as on the host), so
// the xrt backend drives either. Each pointer has its own AXI bundle, which
// the link config maps to its own HBM pseudo-channel. The body is
// fpps_pe_array.h's, which CI also compiles natively and checks against the
// reference (tests/hls_wrapper_test.cpp), with and without __SYNTHESIS__.
// Under synthesis the target is first copied on chip (the paper keeps all
// point data on chip): FPPS_MAX_TARGET points, about 1.5 MB in URAM for
// 131072; a larger target is refused (fppsTargetTooLarge), not truncated.
// The URAM reads get 3 cycles of latency (BIND_STORAGE): URAM cascades
// across a clock region need the pipeline registers to meet 300 MHz.
#include "nn_accumulate_hls.h"

#include <cmath>
#include <cstdint>

#include "fpps_common.h"
#include "fpps_pe_array.h"

extern "C" void nn_accumulate(const float* source, unsigned n_source, const float* tx, const float* ty, const float* tz,
                              unsigned n_blocks, fpps_float4 r0, fpps_float4 r1, fpps_float4 r2, fpps_float4 origin,
                              fpps_float4 scales, std::int64_t* partials, int* best_index, float* best_dist) {
  FPPS_HLS(INTERFACE m_axi port = source bundle = gmem0 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = tx bundle = gmem1 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = ty bundle = gmem2 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = tz bundle = gmem3 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = partials bundle = gmem4 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = best_index bundle = gmem5 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = best_dist bundle = gmem6 offset = slave)
  const float m[12] = {r0.s[0], r0.s[1], r0.s[2], r0.s[3], r1.s[0], r1.s[1],
                       r1.s[2], r1.s[3], r2.s[0], r2.s[1], r2.s[2], r2.s[3]};
  const float o[3] = {origin.s[0], origin.s[1], origin.s[2]}, k[3] = {scales.s[0], scales.s[1], scales.s[2]};
  const unsigned n_target = 16 * n_blocks;
#ifdef __SYNTHESIS__
  if (n_target > FPPS_MAX_TARGET) {  // the on-chip copy would hold only part of it
    partials[0] = fppsTargetTooLarge(FPPS_MAX_TARGET);
    for (int j = 1; j < FPPS_SLOTS; ++j) partials[j] = 0;
    return;
  }
  static float x[FPPS_MAX_TARGET], y[FPPS_MAX_TARGET], z[FPPS_MAX_TARGET];
  FPPS_HLS(BIND_STORAGE variable = x type = ram_2p impl = uram latency = 3)
  FPPS_HLS(BIND_STORAGE variable = y type = ram_2p impl = uram latency = 3)
  FPPS_HLS(BIND_STORAGE variable = z type = ram_2p impl = uram latency = 3)
  for (unsigned j = 0; j < n_target; ++j) {  // one burst per coordinate array
    FPPS_HLS(PIPELINE II = 1)
    FPPS_HLS(LOOP_TRIPCOUNT min = 16 max = FPPS_MAX_TARGET_HINT)
    x[j] = tx[j];
    y[j] = ty[j];
    z[j] = tz[j];
  }
  fpps_pe_array_nn(source, n_source, x, y, z, n_target, m, o, k, scales.s[3], partials, best_index, best_dist);
#else
  fpps_pe_array_nn(source, n_source, tx, ty, tz, n_target, m, o, k, scales.s[3], partials, best_index, best_dist);
#endif
}
