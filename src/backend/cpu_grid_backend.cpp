#include "backend/cpu_grid_backend.h"

#include <algorithm>
#include <cmath>
#include <utility>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "backend/inliers.h"
#include "cloud/kernel_math.h"
#include "cloud/spatial_order.h"
#include "cloud/thread_count.h"

namespace fpps {
namespace {

// Values kept per query (`stride` each, in spatial order) in the caller's order.
template <typename T>
std::vector<T> callerOrder(const std::vector<std::uint32_t>& order, const T* by_query, std::size_t stride) {
  std::vector<T> out(order.size() * stride);
  for (std::size_t q = 0; q < order.size(); ++q)
    std::copy_n(by_query + stride * q, stride, out.data() + stride * std::size_t(order[q]));
  return out;
}

}  // namespace

CpuGridBackend::CpuGridBackend(const BackendOptions& options) : threads_(threadCount(options.threads)) {}

std::string CpuGridBackend::description() const {
  std::string d = "cpu (exact grid search, " + std::to_string(threads_) + (threads_ == 1 ? " thread" : " threads");
  if (grid_) d += "; " + grid_->describe();
  if (cache_answers_ >= 0)
    d += "; match caches answered " + std::to_string(cache_answers_) + " of " + std::to_string(order_.size()) +
         " queries of the latest call";
  if (!fallback_reason_.empty()) d += "; " + fallback_reason_;
  return d + ")";
}

void CpuGridBackend::setTarget(const TargetModel& model) {
  const PointCloud& target = modelPoints(model);
  flann_.reset();
  target_ = PointCloud();
  model_grid_ = model.grid;
  // The model's grid, or a bare target's at the radius known from before,
  // holds the same points: no copy is kept (target() recovers them). Else
  // (a bare target first, or a model no grid serves) a copy.
  const bool bare = model.max_squared_distance == 0;
  if (!model_grid_ && bare && grid_) try {
      const double radius = grid_->radius;
      const int reach = grid_->reach;
      model_grid_ = std::make_shared<TargetGrid>(buildDensityGrid(target, radius, reach, recycle(grid_)));
    } catch (const std::length_error&) {
    }
  grid_ = model_grid_;
  resetMatches();
  if (grid_) {
    bounds_.setTargetBox(grid_->lo, grid_->hi);  // the grid's pass measured the box
    return;
  }
  bounds_.setTarget(target);
  target_ = target;
}

const PointCloud& CpuGridBackend::target() {
  if (target_.empty() && grid_) target_ = grid_->points();
  return target_;
}

void CpuGridBackend::setSource(const PointCloud& source) {
  const PointBox box = pointBox(source);  // one pass for both
  if (box.probe == 0) {
    bounds_.setSourceBox(box.lo, box.hi, source.size());
  } else {
    bounds_.setSource(source);  // throws, naming the problem
  }
  order_ = spatialOrder(source, box);
  const long n = long(source.size());
  ordered_source_.resize(4 * source.size());  // the only copy kept
#pragma omp parallel for schedule(static) num_threads(threads_) if (n > 50000)
  for (long q = 0; q < n; ++q)
    std::copy_n(source.data() + 4 * std::size_t(order_[std::size_t(q)]), 4, ordered_source_.data() + 4 * q);
  resetMatches();
  if (flann_) flann_->setSource(source);
}

void CpuGridBackend::resetMatches() {
  cache_answers_ = -1;
  hints_.resize(order_.size());  // (written as the next search meets each query: fresh_)
  cache_i_.resize(order_.size() * FPPS_CACHE_INTS);
  cache_f_.resize(order_.size() * FPPS_CACHE_FLOATS);
  fresh_ = true;
}

Backend& CpuGridBackend::fallback() {
  if (!flann_) {
    flann_ = std::make_unique<FlannBackend>(BackendOptions{});
    flann_->setTarget(target());
    const std::vector<float> xyzw = callerOrder(order_, ordered_source_.data(), 4);  // FLANN's indices are the caller's
    flann_->setSource(PointCloud::fromBuffer(xyzw.data(), order_.size(), 4));
  }
  return *flann_;
}

FixedPointSums CpuGridBackend::search(const Eigen::Matrix4f& T, double max_squared_distance,
                                      const FixedPointScales& k) {
  const TargetGrid& g = *grid_;
  const kernel::fpps_grid view = g.view();
  const kernel::RowMajorTransform m = kernel::toRowMajor(T);
  const float limit = floatThreshold(max_squared_distance), scales[3] = {k.linear, k.product, k.squared};
  const long n = long(order_.size());
  nearest_.resize(std::size_t(n));  // every query's entries are written below
  distances_.resize(std::size_t(n));
  FixedPointSums total{};
  // After a reset, each query's state is cleared where the search meets it
  // anyway, not by a separate pass over megabytes of match caches: -2, no
  // cache and no last position, and no hint.
  const bool fresh = std::exchange(fresh_, false);
  std::uint64_t answered = 0, searched = 0, collected = 0, scanned = 0;
  // Runs of 256 queries, in spatial order, share cells in cache (shorter
  // runs are slower: docs/performance.md#tuning-choices).
#pragma omp parallel num_threads(threads_) reduction(+ : answered, searched, collected, scanned)
  {
    FixedPointSums acc{};  // integer partial sums: any split gives the same total
#pragma omp for schedule(dynamic, 256)
    for (long q = 0; q < n; ++q) {
      prefetchMatchCache(std::size_t(q + kPrefetchAhead < n ? q + kPrefetchAhead : q));
      float s[3];
      kernel::fpps_move(m.data(), ordered_source_.data() + 4 * q, s);
      int best;
      float d2;
      std::uint32_t candidates = 0;
      if (fresh) {
        cache_i_[FPPS_CACHE_INTS * std::size_t(q)] = -2;
        hints_[std::size_t(q)] = FPPS_NO_INDEX;
      }
      // The point's cache answers when it can; else a search, from the
      // previous match (an upper bound: prunes, never changes results).
      const int how = kernel::fpps_cached_nearest(s, &view, g.reach, limit, hints_[std::size_t(q)],
                                                  cache_f_.data() + FPPS_CACHE_FLOATS * q,
                                                  cache_i_.data() + FPPS_CACHE_INTS * q, &best, &d2, &candidates);
      answered += how == FPPS_BY_CACHE;
      searched += (how & FPPS_BY_SEARCH) != 0;
      collected += (how & FPPS_BY_COLLECT) != 0;
      scanned += candidates;
      hints_[std::size_t(q)] = best;
      kernel::fpps_record_point(acc.data(), std::uint32_t(q), s, best, best == FPPS_NO_INDEX ? best : g.original[best],
                                d2, g.x.data(), g.y.data(), g.z.data(), k.origin.data(), scales, limit, nearest_.data(),
                                distances_.data());
    }
#pragma omp critical
    for (int j = 0; j < kMomentSlots; ++j) total[j] += acc[j];
  }
  cache_answers_ = long(answered);
  counts_ += {std::uint64_t(n), answered, searched, collected, scanned};
  return total;
}

bool CpuGridBackend::gridUsable(double max_squared_distance) {
  std::string why;
  // The target itself is needed only for a rebuild (target() may recover it from the grid).
  const double r = std::sqrt(max_squared_distance);
  const bool same = (grid_ && grid_->radius == r) || (model_grid_ && model_grid_->radius == r);
  const GridState state = ensureGrid(grid_, model_grid_, same ? target_ : target(), max_squared_distance, why);
  if (state == GridState::Rebuilt) resetMatches();
  fallback_reason_ = state == GridState::Unusable ? why + ": FLANN fallback" : "";  // of the latest call
  if (state == GridState::Unusable) cache_answers_ = -1;
  return state != GridState::Unusable;
}

bool CpuGridBackend::accumulate(const Pass& pass, PassSums& sums) {
  if (pass.cost != FusedCost::Moments) return false;
  if (!gridUsable(pass.max_squared_distance)) return fallback().accumulate(pass, sums);
  const FixedPointScales k = bounds_.scales(pass.T, pass.max_squared_distance);
  sums.moments = toMoments(search(pass.T, pass.max_squared_distance, k), k);
  return true;
}

Correspondences CpuGridBackend::correspondences(const Eigen::Matrix4f& T, double max_squared_distance) {
  if (!gridUsable(max_squared_distance)) return fallback().correspondences(T, max_squared_distance);
  const FixedPointScales k = bounds_.scales(T, max_squared_distance);
  search(T, max_squared_distance, k);
  return inlierCorrespondences(callerOrder(order_, nearest_.data(), 1), callerOrder(order_, distances_.data(), 1),
                               grid_->givenPoints(), floatThreshold(max_squared_distance));
}

}  // namespace fpps
