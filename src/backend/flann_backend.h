#pragma once
#include <flann/flann.hpp>

#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"

namespace fpps {

// The CPU reference: FLANN's exact k-d tree configured as PCL 1.13 configures
// it (KDTreeSingleIndex, leaf size 15, eps 0, sorted); ties for the nearest
// go to the lowest target index, as on every backend.
class FlannBackend : public Backend {
 public:
  explicit FlannBackend(const BackendOptions& options);
  std::string name() const override { return "flann"; }
  std::string description() const override;
  void setTarget(const TargetModel& target) override;
  void setSource(const PointCloud& source) override;
  bool accumulate(const Pass& pass, PassSums& sums) override;  // point-to-point only
  Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) override;

 private:
  Moments moments(const Eigen::Matrix4f& T, double max_squared_distance);
  // Transforms the source by T and fills nearest_/distances_ for every point.
  void search(const Eigen::Matrix4f& T);
  // FLANN's exact k nearest of each query, sorted by distance (k per query).
  void knn(const PointCloud& queries, std::size_t k, std::vector<std::size_t>& index, std::vector<float>& dist) const;
  // For the queries whose two nearest tied: the lowest index among all
  // equally near targets.
  void resolveTies(std::vector<std::size_t> tied);

  // The points in the tree: the target's distinct positions (first_: their
  // target indices), or the target itself when all are distinct.
  const PointCloud& tree() const { return first_.empty() ? target_ : tree_points_; }
  std::size_t given(std::size_t tree_index) const { return first_.empty() ? tree_index : first_[tree_index]; }

  int threads_;
  MomentBounds bounds_;
  PointCloud target_, source_, moved_, tree_points_;
  std::vector<std::size_t> first_;
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index_;
  std::vector<std::size_t> nearest_;
  std::vector<float> distances_;
};

}  // namespace fpps
