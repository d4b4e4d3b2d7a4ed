#pragma once
// What a backend returns per iteration: the moments of the inlier
// correspondences (the paper's "result accumulator"), enough to solve
// point-to-point ICP. Sums are of coordinates relative to `origin` (a point
// near the clouds), so that far-from-zero coordinates lose no precision.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace fpps {

struct Moments {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::uint64_t count = 0;                                      // inlier correspondences
  Eigen::Vector3d sum_source = Eigen::Vector3d::Zero();         // sum of transformed source points s
  Eigen::Vector3d sum_target = Eigen::Vector3d::Zero();         // sum of matched target points t
  Eigen::Matrix3d sum_target_source = Eigen::Matrix3d::Zero();  // sum of t * s^T
  double sum_squared_distance = 0.0;                            // sum of |t - s|^2

  void add(const float* s, const float* t, double d2);  // absolute s and t
  double meanSquaredDistance() const { return count ? sum_squared_distance / double(count) : 0.0; }
};

// One inlier: source point `source_index` matched to target point `target_index`.
struct Correspondence {
  std::uint32_t source_index;
  std::uint32_t target_index;
  float squared_distance;
};

using Correspondences = std::vector<Correspondence>;

}  // namespace fpps
