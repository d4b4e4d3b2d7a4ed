#include "cloud/spatial_order.h"

#include "cloud/radix_sort.h"

namespace fpps {

std::vector<std::uint32_t> spatialOrder(const PointCloud& points, const PointBox& box) {
  const std::size_t n = points.size();
  const float* p = points.data();
  const float *lo = box.lo, *hi = box.hi;
  auto spread = [](std::uint32_t v) {  // 10 bits -> every third bit
    v &= 0x3ffu;
    v = (v | v << 16) & 0x30000ffu;
    v = (v | v << 8) & 0x300f00fu;
    v = (v | v << 4) & 0x30c30c3u;
    return (v | v << 2) & 0x9249249u;
  };
  // Per calling thread, not the grid's arrays: each keeps its size from frame to frame.
  thread_local RadixScratch own;
  thread_local std::vector<std::uint64_t> own_keys;
  std::vector<std::uint64_t>& keyed = own_keys;  // 30-bit code << 32 | index (the loop's threads share it)
  keyed.resize(n);
  float scale[3];  // (any order gives the same results: this one is for the caches)
  for (int a = 0; a < 3; ++a) scale[a] = hi[a] > lo[a] ? 1023.0f / (hi[a] - lo[a]) : 0.0f;
#pragma omp parallel for schedule(static) if (n > 16384)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const float t = (p[4 * i + a] - lo[a]) * scale[a];
      code |= spread(std::uint32_t(int(t > 0 ? (t < 1023.0f ? t : 1023.0f) : 0.0f))) << a;  // NaN: 0
    }
    keyed[i] = std::uint64_t(code) << 32 | i;
  }
  radixSortByHigh(keyed, 30, own);
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = std::uint32_t(keyed[i]);
  return order;
}

}  // namespace fpps
