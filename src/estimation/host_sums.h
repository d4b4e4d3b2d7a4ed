#pragma once
// The host adapter: a cost's integer sums over a backend's correspondences,
// for every backend and cost it does not fuse (FLANN, brute force, the cpu
// backend's point-to-plane, GICP everywhere). Each term comes from the
// source point moved by T as the backends move it, so the sums are those a
// fused pass gives; integer partial sums, so any split over threads gives
// the same total.
#include "cloud/kernel_math.h"
#include "cloud/thread_count.h"
#include "fpps/moments.h"

namespace fpps {

// Sums `add(part, s, c)` over the matches, s = T * source[c.source_index].
template <typename Sums, typename Add>
Sums sumOverMatches(const Correspondences& matches, const float* source, const Eigen::Matrix4f& T, int threads,
                    Add add) {
  const kernel::RowMajorTransform m = kernel::toRowMajor(T);
  Sums sums{};
  const long n = long(matches.size());
#pragma omp parallel num_threads(threadCount(threads)) if (n > 2048)
  {
    Sums part{};
#pragma omp for schedule(static)
    for (long i = 0; i < n; ++i) {
      const Correspondence& c = matches[std::size_t(i)];
      float s[3];
      kernel::fpps_move(m.data(), source + 4 * c.source_index, s);
      add(part, s, c);
    }
#pragma omp critical
    for (std::size_t j = 0; j < sums.size(); ++j) sums[j] += part[j];
  }
  return sums;
}

}  // namespace fpps
