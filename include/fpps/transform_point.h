#pragma once
// The one definition of "move a point by T" and "squared distance" on the host.
// The OpenCL kernels evaluate exactly the same float expressions in the same
// order with contraction off, so host and device results are bit-identical and
// every backend sees the same correspondences.
#include <Eigen/Core>
#include <array>

namespace fpps {

using RowMajorTransform = std::array<float, 12>;  // rows 0..2 of T, row-major

inline RowMajorTransform toRowMajor(const Eigen::Matrix4f& T) {
  RowMajorTransform m{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m[4 * r + c] = T(r, c);
  return m;
}

inline void transformPoint(const RowMajorTransform& m, const float* p, float* q) {
  q[0] = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
  q[1] = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
  q[2] = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11];
}

inline float squaredDistance(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace fpps
