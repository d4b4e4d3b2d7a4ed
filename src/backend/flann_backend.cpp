#include "flann_backend.h"

#include <stdexcept>

namespace fpps {
namespace {
constexpr std::size_t kPointBytes = 4 * sizeof(float);  // x y z w
flann::Matrix<float> asMatrix(const PointCloud& c) {
  return flann::Matrix<float>(const_cast<float*>(c.data()), c.size(), 3, kPointBytes);
}
}  // namespace

FlannBackend::FlannBackend(const BackendOptions& options) : threads_(options.threads < 1 ? 1 : options.threads) {}

std::string FlannBackend::description() const {
  return "flann (k-d tree, leaf 15, " + std::to_string(threads_) + " thread" + (threads_ > 1 ? "s)" : ")");
}

void FlannBackend::setTarget(const PointCloud& target) {
  if (target.empty()) throw std::invalid_argument("fpps: target cloud is empty");
  bounds_.setTarget(target);
  target_ = target;
  index_ =
      std::make_unique<flann::Index<flann::L2_Simple<float>>>(asMatrix(target_), flann::KDTreeSingleIndexParams(15));
  index_->buildIndex();
}

void FlannBackend::setSource(const PointCloud& source) {
  bounds_.setSource(source);
  source_ = source;
}

void FlannBackend::search(const Eigen::Matrix4f& T) {
  if (!index_) throw std::logic_error("fpps: flann backend has no target");
  moved_ = transformed(source_, T);
  nearest_.assign(moved_.size(), 0);
  distances_.assign(moved_.size(), 0.0f);
  if (moved_.empty()) return;
  flann::Matrix<std::size_t> indices(nearest_.data(), moved_.size(), 1);
  flann::Matrix<float> dists(distances_.data(), moved_.size(), 1);
  flann::SearchParams params(-1, 0.0f, true);
  params.cores = threads_;
  index_->knnSearch(asMatrix(moved_), indices, dists, 1, params);
}

Moments FlannBackend::accumulate(const Eigen::Matrix4f& T, double max_squared_distance) {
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
