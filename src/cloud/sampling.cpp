#include "fpps/sampling.h"

#include <algorithm>
#include <numeric>
#include <random>

namespace fpps {
namespace {
// Uniform in [0, bound) by rejection, independent of the standard library.
std::uint64_t draw(std::mt19937_64& rng, std::uint64_t bound) {
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % bound;
  std::uint64_t r;
  do r = rng();
  while (r >= limit);
  return r % bound;
}
}  // namespace

std::vector<std::size_t> sampleIndices(std::size_t size, std::size_t n, std::uint64_t seed) {
  std::vector<std::size_t> all(size);
  std::iota(all.begin(), all.end(), std::size_t(0));
  if (n >= size) return all;
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < n; ++i) std::swap(all[i], all[i + draw(rng, size - i)]);  // partial Fisher-Yates
  all.resize(n);
  std::sort(all.begin(), all.end());
  return all;
}

PointCloud randomSample(const PointCloud& cloud, std::size_t n, std::uint64_t seed) {
  return subset(cloud, sampleIndices(cloud.size(), n, seed));
}

}  // namespace fpps
