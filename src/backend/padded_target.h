#pragma once
// The brute-force kernels' view of a target: x, y and z arrays padded to
// whole 16-point blocks with +inf (which never wins a nearest-neighbour test).
#include <array>
#include <limits>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

constexpr std::size_t kTargetBlock = 16;

inline std::array<std::vector<float>, 3> paddedTarget(const PointCloud& target) {
  const std::size_t blocks = (target.size() + kTargetBlock - 1) / kTargetBlock;
  std::array<std::vector<float>, 3> xyz;
  for (auto& v : xyz) v.assign(blocks * kTargetBlock, std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < target.size(); ++i)
    for (int k = 0; k < 3; ++k) xyz[k][i] = target.data()[4 * i + k];
  return xyz;
}

}  // namespace fpps
