#include "flann_backend.h"

#include <algorithm>
#include <stdexcept>

#include "cloud/distinct_points.h"

namespace fpps {
namespace {
constexpr std::size_t kPointBytes = 4 * sizeof(float);  // x y z w
flann::Matrix<float> asMatrix(const PointCloud& c) {
  return flann::Matrix<float>(const_cast<float*>(c.data()), c.size(), 3, kPointBytes);
}
}  // namespace

FlannBackend::FlannBackend(const BackendOptions& options) : threads_(options.threads < 1 ? 1 : options.threads) {}

std::string FlannBackend::description() const {
  const std::string tree_size = index_ ? ", " + std::to_string(tree().size()) + " distinct of " +
                                             std::to_string(target_.size()) + " target points"
                                       : "";
  return "flann (k-d tree, leaf 15, " + std::to_string(threads_) + " thread" + (threads_ > 1 ? "s" : "") + tree_size +
         ")";
}

void FlannBackend::setTarget(const TargetModel& model) {
  const PointCloud& target = modelPoints(model);
  bounds_.setTarget(target);
  target_ = target;
  // The tree holds each position once: a stack of repeats would otherwise
  // tie for every query near it, and the tie rule ask for all of them.
  first_ = firstOfEachPosition(target_);
  tree_points_ = first_.empty() ? PointCloud() : subset(target_, first_);
  index_ =
      std::make_unique<flann::Index<flann::L2_Simple<float>>>(asMatrix(tree()), flann::KDTreeSingleIndexParams(15));
  index_->buildIndex();
}

void FlannBackend::setSource(const PointCloud& source) {
  bounds_.setSource(source);
  source_ = source;
}

void FlannBackend::search(const Eigen::Matrix4f& T) {
  if (!index_) throw std::logic_error("fpps: flann backend has no target");
  moved_ = transformed(source_, T);
  const std::size_t n = moved_.size(), k = std::min<std::size_t>(2, tree().size());
  nearest_.assign(n, 0);
  distances_.assign(n, 0.0f);
  if (n == 0) return;
  // The two nearest, so that a tie for the nearest shows: ties go to the
  // lowest target index, as on every other backend (FLANN's own pick among
  // equally near points follows its tree).
  std::vector<std::size_t> index(n * k);
  std::vector<float> dist(n * k);
  knn(moved_, k, index, dist);
  std::vector<std::size_t> tied;
  for (std::size_t i = 0; i < n; ++i) {
    nearest_[i] = given(index[i * k]);
    distances_[i] = dist[i * k];
    if (k > 1 && dist[i * k + 1] == dist[i * k]) tied.push_back(i);
  }
  resolveTies(std::move(tied));
}

void FlannBackend::knn(const PointCloud& queries, std::size_t k, std::vector<std::size_t>& index,
                       std::vector<float>& dist) const {
  flann::Matrix<std::size_t> indices(index.data(), queries.size(), k);
  flann::Matrix<float> dists(dist.data(), queries.size(), k);
  flann::SearchParams params(-1, 0.0f, true);  // exact, sorted by distance
  params.cores = threads_;
  index_->knnSearch(asMatrix(queries), indices, dists, k, params);
}

void FlannBackend::resolveTies(std::vector<std::size_t> tied) {
  // Twice as many neighbours each round, until the farthest returned is
  // farther than the nearest: then every equally near target was seen.
  for (std::size_t k = 4; !tied.empty(); k *= 2) {
    k = std::min(k, tree().size());
    PointCloud queries;
    for (std::size_t i : tied) queries.push_back(moved_.point(i));
    std::vector<std::size_t> index(tied.size() * k);
    std::vector<float> dist(tied.size() * k);
    knn(queries, k, index, dist);
    std::vector<std::size_t> again;
    for (std::size_t j = 0; j < tied.size(); ++j) {
      const float* d = dist.data() + j * k;
      const std::size_t* t = index.data() + j * k;
      std::size_t lowest = t[0];  // the tree's order is the target's: its lowest index is the target's
      for (std::size_t m = 1; m < k && d[m] == d[0]; ++m) lowest = std::min(lowest, t[m]);
      nearest_[tied[j]] = given(lowest);
      if (k < tree().size() && d[k - 1] == d[0]) again.push_back(tied[j]);
    }
    tied.swap(again);
  }
}

bool FlannBackend::accumulate(const Pass& pass, PassSums& sums) {
  if (pass.cost != FusedCost::Moments) return false;
  sums.moments = moments(pass.T, pass.max_squared_distance);
  return true;
}

Moments FlannBackend::moments(const Eigen::Matrix4f& T, double max_squared_distance) {
  search(T);
  const float limit = floatThreshold(max_squared_distance);
  const FixedPointScales scales = bounds_.scales(T, max_squared_distance);
  FixedPointSums sums{};
  for (std::size_t i = 0; i < moved_.size(); ++i)
    if (distances_[i] <= limit)
      addFixedPoint(sums, scales, moved_.data() + 4 * i, target_.data() + 4 * nearest_[i], distances_[i]);
  return toMoments(sums, scales);
}

Correspondences FlannBackend::correspondences(const Eigen::Matrix4f& T, double max_squared_distance) {
  search(T);
  const float limit = floatThreshold(max_squared_distance);
  Correspondences out;
  for (std::size_t i = 0; i < moved_.size(); ++i)
    if (distances_[i] <= limit)
      out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(nearest_[i]), distances_[i]});
  return out;
}

}  // namespace fpps
