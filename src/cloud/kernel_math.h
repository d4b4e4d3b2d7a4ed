#pragma once
// The host's view of kernels/cl/fpps_*.h: the very arithmetic the
// OpenCL kernels run, compiled as C++ (with contraction off) for the host.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#if defined(__x86_64__) && !defined(__SYNTHESIS__)
#include <xmmintrin.h>
#define FPPS_HOST_SSE 1  // fpps_round_even: cvtss2si
#endif

#include "cloud/host_clones.h"
#ifdef FPPS_HOST_CLONES_ON
#define FPPS_SPAN_FN FPPS_HOST_CLONES inline  // the candidate scans
#endif

namespace fpps::kernel {
#include "fpps_common.h"
#include "fpps_grid_knearest.h"
#include "fpps_grid_search.h"
#include "fpps_match_cache.h"
#include "fpps_moments.h"
#include "fpps_normals.h"

using RowMajorTransform = std::array<float, 12>;  // rows 0..2 of T

inline RowMajorTransform toRowMajor(const Eigen::Matrix4f& T) {
  RowMajorTransform m{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m[4 * r + c] = T(r, c);
  return m;
}
}  // namespace fpps::kernel
