#include "cloud/distinct_points.h"

#include <cstdint>
#include <cstring>

namespace fpps {
namespace {

std::uint64_t positionHash(const float* p) {
  std::uint32_t b[3];
  std::memcpy(b, p, sizeof b);
  std::uint64_t h = b[0] * 0x9e3779b97f4a7c15ull;
  h ^= (h >> 29) ^ (b[1] * 0xbf58476d1ce4e5b9ull);
  h ^= (h >> 31) ^ (b[2] * 0x94d049bb133111ebull);
  return h ^ (h >> 32);
}

}  // namespace

std::vector<std::size_t> firstOfEachPosition(const PointCloud& cloud) {
  const std::size_t n = cloud.size();
  std::size_t slots = 16;
  while (slots < 2 * n) slots <<= 1;
  constexpr std::uint32_t kEmpty = 0xffffffffu;
  std::vector<std::uint32_t> table(slots, kEmpty);  // slot -> the first index at a position
  std::vector<unsigned char> repeat(n, 0);
  std::size_t repeats = 0;
  const float* p = cloud.data();
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t s = positionHash(p + 4 * i) & (slots - 1);
    while (table[s] != kEmpty && std::memcmp(p + 4 * table[s], p + 4 * i, 3 * sizeof(float)) != 0)
      s = (s + 1) & (slots - 1);
    if (table[s] == kEmpty)
      table[s] = std::uint32_t(i);
    else
      repeat[i] = 1, ++repeats;
  }
  std::vector<std::size_t> first;
  if (repeats == 0) return first;
  first.reserve(n - repeats);
  for (std::size_t i = 0; i < n; ++i)
    if (!repeat[i]) first.push_back(i);
  return first;
}

}  // namespace fpps
