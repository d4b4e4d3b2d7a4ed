#pragma once
// Where one align() spent its time, phase by phase, and what the search did:
// the numbers behind `fpps bench --profile`. Timing costs a clock read per
// phase and iteration; the counts are per-thread sums, so it is always on.
#include <cstdint>

namespace fpps {

// What a backend's searches did, summed over its life (take differences).
// Backends that do not count leave it zero (queries == 0).
struct SearchCounts {
  std::uint64_t queries = 0;     // nearest-neighbour queries answered
  std::uint64_t by_cache = 0;    // answered by a point's match cache, no search
  std::uint64_t searched = 0;    // grid searches
  std::uint64_t collected = 0;   // match caches collected (a search that keeps the nearest few)
  std::uint64_t candidates = 0;  // target points examined by searches and collections

  SearchCounts& operator+=(const SearchCounts& o) {
    queries += o.queries;
    by_cache += o.by_cache;
    searched += o.searched;
    collected += o.collected;
    candidates += o.candidates;
    return *this;
  }
  SearchCounts operator-(const SearchCounts& o) const {
    return {queries - o.queries, by_cache - o.by_cache, searched - o.searched, collected - o.collected,
            candidates - o.candidates};
  }
};

struct AlignProfile {
  double target_ms = 0;       // the backend takes the target model (upload, tree, the normals it estimates)
  double source_ms = 0;       // the backend takes the source (spatial order, upload)
  double search_prep_ms = 0;  // the target model's grid for this distance
  double normals_ms = 0;      // point-to-plane's target normals on the host (given, k nearest); GICP's covariances
  double search_ms = 0;       // every iteration's transform, search and sums (normals on demand included)
  double solve_ms = 0;        // every iteration's estimate (SVD / LLS) and convergence test
  int iterations = 0;
  SearchCounts counts;  // this align's searches

  double preparationMs() const { return target_ms + source_ms + search_prep_ms + normals_ms; }
  AlignProfile& operator+=(const AlignProfile& o) {  // sums over aligns
    target_ms += o.target_ms;
    source_ms += o.source_ms;
    search_prep_ms += o.search_prep_ms;
    normals_ms += o.normals_ms;
    search_ms += o.search_ms;
    solve_ms += o.solve_ms;
    iterations += o.iterations;
    counts += o.counts;
    return *this;
  }
};

}  // namespace fpps
