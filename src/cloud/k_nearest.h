#pragma once
// fpps's own exact k-nearest search of a cloud's points among themselves
// (the neighbourhoods of k-nearest normals and GICP's covariances): the
// search grid, with cells sized for k from the cloud's own density, and
// fpps_grid_knearest (kernels/cl/fpps_grid_knearest.h) over it, batched over
// the cores. Neighbours come nearest first, ties to the lower index: the
// same answer whatever searches, at any thread count.
#include <cstdint>
#include <vector>

#include "cloud/target_grid.h"
#include "fpps/point_cloud.h"

namespace fpps {

// Points a grid cell holds on average that the search is fastest at, per
// neighbour asked for (docs/performance.md#the-k-nearest-search).
constexpr double kPointsPerCellPerNeighbor = 0.3;

class KNearestSearch {
 public:
  // Throws std::invalid_argument for an empty cloud, a non-finite point or k < 1.
  KNearestSearch(const PointCloud& cloud, int k);
  // The k nearest points (the point itself included) of each of `queries`
  // (indices into the cloud): rows of k indices and squared distances,
  // ascending by (distance, index); k is capped at the cloud's size.
  void search(const std::vector<std::uint32_t>& queries, int threads, std::vector<std::uint32_t>& index,
              std::vector<float>& d2) const;
  std::size_t k() const { return k_; }
  const TargetGrid& grid() const { return grid_; }

 private:
  std::vector<std::uint32_t> inGridOrder(const std::vector<std::uint32_t>& queries) const;
  const PointCloud* cloud_;
  std::size_t k_;
  TargetGrid grid_;
  std::vector<std::uint32_t> rank_;  // point -> its position in the grid's order
};

}  // namespace fpps
