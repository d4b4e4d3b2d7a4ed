#pragma once
// Target normals for point-to-plane ICP: PCA of each point's neighbourhood
// (PCL's NormalEstimation: the eigenvector of the smallest eigenvalue of the
// neighbours' covariance, flipped towards the viewpoint). The neighbourhood is
// every point within a radius, found with the exact grid search, or the k
// nearest points (small_gicp's and fast_gicp's), from fpps's exact k-nearest
// search (ties to the lower index: the same on every backend). A
// neighbourhood with too few points has no normal: it is flagged (zero
// vector, w = 0) and excluded from the estimate, never NaN.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

struct TargetGrid;
struct NearestNeighbors;  // normals.cpp: the exact k-nearest search of the k-nearest normals

struct NormalOptions {
  double radius = 0.5;                                  // neighbours within this distance (m), the query point included
  int neighbors = 0;                                    // > 0: the k nearest instead (the query point included)
  int min_neighbors = 5;                                // fewer: no normal
  int threads = 0;                                      // 0: all cores
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  // the sensor, for orientation
};

struct Normals {
  std::vector<float> nxyz;  // x y z w per point; w = 1 with a normal, 0 (and a zero vector) without
  std::size_t valid = 0;
};

// Normals of every point.
Normals estimateNormals(const PointCloud& cloud, const NormalOptions& options = {});

// Whether `grid` (a search grid over `cloud`) is the very grid radius
// normals of `cloud` need with `options`: one grid serves both.
bool gridServesNormals(const TargetGrid& grid, const PointCloud& cloud, const NormalOptions& options);

// Normals on demand: ICP needs them only at target points that become
// correspondences, a few thousand of a scan's 120k. Each point's normal is
// computed once, the same whenever it is asked for.
class NormalField {
 public:
  // `search`: a grid over the same cloud (a backend's), used instead of a
  // new one when it is the very grid the normals need.
  NormalField(const PointCloud& cloud, const NormalOptions& options,
              std::shared_ptr<const TargetGrid> search = nullptr);
  ~NormalField();
  // The same for another cloud, in this field's memory.
  void reset(const PointCloud& cloud, const NormalOptions& options, std::shared_ptr<const TargetGrid> search = nullptr);
  // Computes the normals of `indices` not yet known (in parallel).
  void require(const std::vector<std::uint32_t>& indices);
  const float* normal(std::size_t i) const { return normals_.nxyz.data() + 4 * i; }
  const Normals& normals() const { return normals_; }

 private:
  const PointCloud* cloud_ = nullptr;
  NormalOptions options_;
  std::shared_ptr<const TargetGrid> grid_;
  std::unique_ptr<NearestNeighbors> knn_;
  Normals normals_;
  std::vector<std::uint8_t> known_;
};

}  // namespace fpps
