#pragma once
// Seeded, reproducible random subsampling (the paper's 4096-point sources).
// Uses std::mt19937_64, whose output the C++ standard fixes, and its own
// bounded draw, so the same seed picks the same points on every platform.
#include <cstdint>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

// min(n, size) distinct indices of [0, size), uniformly chosen, ascending.
std::vector<std::size_t> sampleIndices(std::size_t size, std::size_t n, std::uint64_t seed);
PointCloud randomSample(const PointCloud& cloud, std::size_t n, std::uint64_t seed);

}  // namespace fpps
