#pragma once
#include <memory>

#include "backend/flann_backend.h"
#include "backend/scratch_array.h"
#include "cloud/target_grid.h"
#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"

namespace fpps {

// "cpu": the exact grid search on the host's cores (OpenMP), the fastest
// choice without an OpenCL device; each query keeps a match cache that
// answers, exactly, while ICP's steps are small. Same arithmetic and integer sums as the
// kernels, so its results equal every other backend's. Without a finite max
// correspondence distance the grid cannot be exact: it falls back to the
// FLANN tree and says so in description().
class CpuGridBackend : public Backend {
 public:
  explicit CpuGridBackend(const BackendOptions& options);
  std::string name() const override { return "cpu"; }
  std::string description() const override;
  void setTarget(const TargetModel& target) override;
  void setSource(const PointCloud& source) override;
  bool searchesGrid() const override { return true; }
  bool accumulate(const Pass& pass, PassSums& sums) override;  // point-to-point only
  Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) override;
  const TargetGrid* grid() const { return grid_.get(); }
  SearchCounts searchCounts() const override { return counts_; }

 private:
  // Searches every source point; fills nearest_/distances_ (original indices).
  FixedPointSums search(const Eigen::Matrix4f& T, double max_squared_distance, const FixedPointScales& k);
  Backend& fallback();
  // Builds the grid for this distance if needed; false (with the reason kept
  // for description()) when it cannot be exact or would be too large.
  bool gridUsable(double max_squared_distance);
  void resetMatches();
  // Asks for query q's match cache (two lines of floats, one of ints) ahead
  // of its turn: the check is bound by those loads, which the hardware
  // prefetcher does not foresee across the interleaved arrays
  // (docs/performance.md#tuning-choices).
  void prefetchMatchCache(std::size_t q) const {
    const char* f = reinterpret_cast<const char*>(cache_f_.data() + FPPS_CACHE_FLOATS * q);
    __builtin_prefetch(f);
    __builtin_prefetch(f + 64);
    __builtin_prefetch(cache_i_.data() + FPPS_CACHE_INTS * q);
  }
  static constexpr long kPrefetchAhead = 8;  // queries ahead: further gains nothing
  const PointCloud& target();                // the target as given (from the grid when no copy is kept)

  int threads_;
  PointCloud target_;  // empty while a grid holds the target
  MomentBounds bounds_;
  std::shared_ptr<const TargetGrid> model_grid_;  // the target's: its model's, or built at once
  std::shared_ptr<const TargetGrid> grid_;        // the one searched: the model's, or one for another distance
  std::unique_ptr<FlannBackend> flann_;
  std::string fallback_reason_;
  long cache_answers_ = -1;  // of the latest search (-1: none yet)
  SearchCounts counts_;
  std::vector<std::uint32_t> order_;  // queries in spatial order: order_[q] is the source index of query q
  // Per query, in spatial order: the source point (xyzw), its last match
  // (sorted index) and match cache (fpps_match_cache.h; reset when the
  // source or grid changes), and the latest search's match (original index)
  // and squared distance. Read and written in sequence: no gathers.
  std::vector<float> ordered_source_;
  ScratchArray<int> hints_;
  bool fresh_ = true;  // hints and caches not yet cleared since the last reset (search() does it)
  ScratchArray<float> cache_f_;
  ScratchArray<int> cache_i_;
  ScratchArray<int> nearest_;
  ScratchArray<float> distances_;
};

}  // namespace fpps
