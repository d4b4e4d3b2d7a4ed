// nn_accumulate as a Vitis HLS C++ top function, for Vitis 2023.2 and later,
// which no longer compile OpenCL C kernels:
//   v++ -c -t hw --platform xilinx_u50_gen3x16_xdma_5_202210_1 -k nn_accumulate (continued:)
//       -I kernels/cl -D FPPS_PE=16 -o nn_accumulate.xo kernels/hls/nn_accumulate_hls.cpp
// Same arguments, in the same order, as the OpenCL kernel (float4 arguments
// become float[4]), so the xrt backend drives either. The body is
// fpps_pe_array.h's, which CI also compiles natively and checks against the
// reference (tests/hls_wrapper_test.cpp). Under synthesis the target is first
// copied on chip (the paper keeps all point data on chip): FPPS_MAX_TARGET
// points, about 1.5 MB in URAM for 131072.
#include <cmath>
#include <cstdint>

#include "fpps_common.h"
#include "fpps_pe_array.h"

#ifndef FPPS_MAX_TARGET
#define FPPS_MAX_TARGET 131072
#endif

extern "C" void nn_accumulate(const float* source, unsigned n_source, const float* tx, const float* ty, const float* tz,
                              unsigned n_blocks, const float r0[4], const float r1[4], const float r2[4],
                              const float origin[4], const float scales[4], std::int64_t* partials, int* best_index,
                              float* best_dist) {
  FPPS_HLS(INTERFACE m_axi port = source bundle = gmem0 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = tx bundle = gmem1 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = ty bundle = gmem2 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = tz bundle = gmem3 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = partials bundle = gmem4 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = best_index bundle = gmem4 offset = slave)
  FPPS_HLS(INTERFACE m_axi port = best_dist bundle = gmem4 offset = slave)
  const float m[12] = {r0[0], r0[1], r0[2], r0[3], r1[0], r1[1], r1[2], r1[3], r2[0], r2[1], r2[2], r2[3]};
  const float o[3] = {origin[0], origin[1], origin[2]}, k[3] = {scales[0], scales[1], scales[2]};
  const unsigned n_target = 16 * n_blocks;
#ifdef __SYNTHESIS__
  static float x[FPPS_MAX_TARGET], y[FPPS_MAX_TARGET], z[FPPS_MAX_TARGET];
  FPPS_HLS(BIND_STORAGE variable = x type = ram_2p impl = uram)
  FPPS_HLS(BIND_STORAGE variable = y type = ram_2p impl = uram)
  FPPS_HLS(BIND_STORAGE variable = z type = ram_2p impl = uram)
  for (unsigned j = 0; j < n_target && j < FPPS_MAX_TARGET; ++j) {  // one burst per coordinate array
    FPPS_HLS(PIPELINE II = 1)
    x[j] = tx[j];
    y[j] = ty[j];
    z[j] = tz[j];
  }
  fpps_pe_array_nn(source, n_source, x, y, z, n_target, m, o, k, scales[3], partials, best_index, best_dist);
#else
  fpps_pe_array_nn(source, n_source, tx, ty, tz, n_target, m, o, k, scales[3], partials, best_index, best_dist);
#endif
}
