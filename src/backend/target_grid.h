#pragma once
// The target binned into a uniform grid whose cell is a little larger than the
// maximum correspondence distance r: the exact nearest neighbour within r of
// any point lies in the 27 cells around the point's own cell. Built on the
// host by a counting sort (points reordered by cell, cell start offsets), with
// a dense cell table over the bounding box or, when that would be too large,
// an open-addressing hash. Shared by the OpenCL grid kernel and the native
// "cpu" backend; the search itself is fpps_grid_nearest in fpps_common.h.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

struct TargetGrid {
  float origin[3] = {0, 0, 0};
  float cell = 0, inv_cell = 0;
  int reach = 1;  // cells searched on each side: cell = r / reach (a little more)
  int dims[3] = {0, 0, 0};
  std::uint32_t hash_mask = 0;            // 0: dense table
  std::vector<int> lookup;                // dense: cell linear index -> occupied cell; hash: slot -> occupied cell
  std::vector<std::uint64_t> keys;        // hash only: slot -> packed key (one dummy entry when dense)
  std::vector<std::uint32_t> cell_begin;  // occupied cell c: sorted points [cell_begin[c], cell_begin[c+1])
  std::vector<float> x, y, z;             // target sorted by cell
  std::vector<int> original;              // sorted position -> index in the given cloud
  double radius = 0;                      // the max distance it was built for
  double build_ms = 0;

  std::size_t occupiedCells() const { return cell_begin.empty() ? 0 : cell_begin.size() - 1; }
  std::size_t bytes() const;
  std::string describe() const;
};

// Cells the dense table may have before the hash is used.
constexpr std::size_t kDenseCellLimit = std::size_t(1) << 25;
// Most bytes a grid may take; larger requests throw std::length_error.
constexpr std::size_t kGridMemoryLimit = std::size_t(2) << 30;

// Throws std::invalid_argument for a non-finite or non-positive radius and
// std::length_error when the grid would exceed the memory limit or the
// 2^21-cells-per-axis key range (callers fall back to brute force).
TargetGrid buildTargetGrid(const PointCloud& target, double radius, int reach = 2);

// The points' indices in Morton (Z-curve) order: queries visited in this
// order touch neighbouring cells one after another, so the grid stays in
// cache. The order changes nothing in the results (sums are integers).
std::vector<std::uint32_t> spatialOrder(const PointCloud& points);

// Keeps `grid` fit for an exact search within sqrt(max_squared_distance) of
// `target`: Reused, Rebuilt (callers reset what refers to sorted positions),
// or Unusable with `why` set (no finite distance, or too large: callers fall
// back to another search and report `why`).
enum class GridState { Reused, Rebuilt, Unusable };
GridState ensureGrid(std::unique_ptr<TargetGrid>& grid, const PointCloud& target, double max_squared_distance,
                     std::string& why);

}  // namespace fpps
