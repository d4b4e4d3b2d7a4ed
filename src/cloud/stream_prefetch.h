#pragma once
// Passes over whole clouds (the finiteness survey, the bounding box) ask for the
// next block's cache lines while they read this one: on our VMs the
// hardware prefetcher does not keep up with a cold stream
// (docs/performance.md#tuning-choices). A hint only: results never depend on it.
#include <algorithm>
#include <cstddef>

namespace fpps {

constexpr std::size_t kStreamBlock = 64;  // points (xyzw floats) per block

// Calls body(i) for every point index in [0, n) of an xyzw cloud at p, a
// block at a time, the next block asked for first. Inner loops stay simple,
// so they vectorise as before.
template <typename Body>
void forEachPointStreamed(const float* p, std::size_t n, Body&& body) {
  for (std::size_t block = 0; block < n; block += kStreamBlock) {
    const std::size_t end = std::min(n, block + kStreamBlock), ahead = std::min(n, end + kStreamBlock);
    for (std::size_t j = end; j < ahead; j += 4) __builtin_prefetch(p + 4 * j);  // 4 points a line
    for (std::size_t i = block; i < end; ++i) body(i);
  }
}

}  // namespace fpps
