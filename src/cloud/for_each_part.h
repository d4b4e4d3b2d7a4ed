#pragma once
// A pass over a whole cloud split into contiguous parts, one per thread,
// for the passes whose results combine exactly in any split (minima,
// maxima, flags, independent keys).
#include <cstddef>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace fpps {

// Calls part(from, to, index) for contiguous parts [from, to) of [0, n)
// (from < to), in index order of position: two parts on two threads for
// clouds over 50k points (a pass over a whole scan), else one. Returns the
// number of parts. Callers combine the parts' results in index order.
constexpr int kMostParts = 2;
template <typename Part>
int forEachPart(std::size_t n, Part&& part) {
  if (n == 0) return 0;
  int parts = 1;
#pragma omp parallel num_threads(kMostParts) if (n > 50000)
  {
#ifdef _OPENMP
    const int index = omp_get_thread_num(), team = omp_get_num_threads();
#else
    const int index = 0, team = 1;
#endif
    part(n * std::size_t(index) / std::size_t(team), n * std::size_t(index + 1) / std::size_t(team), index);
    if (index == 0) parts = team;
  }
  return parts;
}

}  // namespace fpps
