#pragma once
// The host's side of a 6-parameter system's slot layout (FPPS_SLOT_* in
// kernels/cl/fpps_moments.h): point-to-plane's and GICP's sums are read, and
// GICP's written, through these.
#include <Eigen/Core>
#include <cstdint>

#include "cloud/kernel_math.h"

namespace fpps {

// The symmetric 6x6 whose upper triangle (by rows) starts at `at`, each slot over `scale`.
inline Eigen::Matrix<double, 6, 6> readTriangle(const std::int64_t* at, double scale) {
  Eigen::Matrix<double, 6, 6> m;
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) m(r, q) = m(q, r) = double(*at++) / scale;
  return m;
}

inline Eigen::Matrix<double, 6, 1> readVector(const std::int64_t* at, double scale) {
  Eigen::Matrix<double, 6, 1> v;
  for (int r = 0; r < 6; ++r) v(r) = double(at[r]) / scale;
  return v;
}

// Adds `fixed(m(r, q))` to the upper triangle starting at `at`.
template <typename Fixed>
void addTriangle(std::int64_t* at, const Eigen::Matrix<double, 6, 6>& m, Fixed fixed) {
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) *at++ += fixed(m(r, q));
}

}  // namespace fpps
