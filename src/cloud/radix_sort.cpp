#include "cloud/radix_sort.h"

#include <algorithm>
#include <utility>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace fpps {

bool radixSortByHigh(std::vector<std::uint64_t>& items, int bits, RadixScratch& w, int skip, int one_pass) {
  const bool once = bits <= one_pass && (std::size_t(1) << bits) <= items.size();
  const int passes = once ? (bits > 0 ? 1 : 0) : (bits + 11) / 12, width = passes ? (bits + passes - 1) / passes : 0;
  const std::size_t buckets = std::size_t(1) << width, n = items.size();
  const int parts = n > 50000 ? 2 : 1;
  w.count.assign(buckets * std::size_t(parts), 0);
  w.sorted.resize(n);
  std::uint64_t *from = items.data(), *to = w.sorted.data();
#pragma omp parallel num_threads(parts) if (parts > 1)
  for (int p = 0; p < passes; ++p) {
#ifdef _OPENMP
    const int part = omp_get_thread_num(), team = omp_get_num_threads();  // 1 when nested
#else
    const int part = 0, team = 1;
#endif
    const std::size_t lo = n * std::size_t(part) / std::size_t(team),
                      hi = n * std::size_t(part + 1) / std::size_t(team);
    const int shift = 32 + skip + p * width;
    std::uint32_t* c = w.count.data() + std::size_t(part) * buckets;
    std::fill(c, c + buckets, 0u);
    for (std::size_t i = lo; i < hi; ++i) ++c[(from[i] >> shift) & (buckets - 1)];
#pragma omp barrier
#pragma omp single
    {
      std::uint32_t sum = 0;
      if (passes == 1) w.bucket_start.resize(buckets + 1);
      for (std::size_t b = 0; b < buckets; ++b) {
        if (passes == 1) w.bucket_start[b] = sum;
        for (int q = 0; q < team; ++q) sum += std::exchange(w.count[std::size_t(q) * buckets + b], sum);
      }
      if (passes == 1) w.bucket_start[buckets] = sum;
    }
    for (std::size_t i = lo; i < hi; ++i) to[c[(from[i] >> shift) & (buckets - 1)]++] = from[i];
#pragma omp barrier
#pragma omp single
    std::swap(from, to);
  }
  if (from != items.data()) items.swap(w.sorted);
  return passes == 1;
}

}  // namespace fpps
