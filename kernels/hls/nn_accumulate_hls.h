// The Vitis HLS C++ top function's interface, shared by the wrapper, the
// host (src/backend/xrt) and the tests.
#pragma once
#include <cstdint>

#include "fpps_build_defaults.h"

#ifndef FPPS_MAX_TARGET
#define FPPS_MAX_TARGET FPPS_DEFAULT_MAX_TARGET  // target points the wrapper keeps on chip (a multiple of 16)
#endif

// Four floats passed by value: like OpenCL's float4, a 16-byte s_axilite
// scalar that XRT's set_arg copies. (An array parameter would become an
// m_axi pointer in the Vitis flow, and the kernel would read the host's
// floats as an address.)
struct fpps_float4 {
  float s[4];
};
static_assert(sizeof(fpps_float4) == 16, "fpps_float4 is the host's 16-byte argument");

// Written to partials[0] (the inlier count) when the target exceeds the
// on-chip capacity: minus the capacity, which no count can be. Nothing else
// is computed then, and the host refuses with the limit in its message.
constexpr std::int64_t fppsTargetTooLarge(std::int64_t capacity) {
  return -capacity;
}

// Same arguments, in the same order, as the OpenCL kernel (nn_accumulate.cl).
extern "C" void nn_accumulate(const float* source, unsigned n_source, const float* tx, const float* ty, const float* tz,
                              unsigned n_blocks, fpps_float4 r0, fpps_float4 r1, fpps_float4 r2, fpps_float4 origin,
                              fpps_float4 scales, std::int64_t* partials, int* best_index, float* best_dist);
