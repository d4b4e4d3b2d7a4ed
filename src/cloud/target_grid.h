#pragma once
// The target binned into a uniform grid of cells a little larger than r /
// reach (r: the maximum correspondence distance), so the exact nearest
// neighbour within r of any point lies within `reach` cells of the point's
// own cell. Built on the host by counting sorts: points in (z, y, x) cell
// order, so a run of cells in a row is one contiguous range, found through
// a table of row segments (dense, or a hash when that would be too large).
// Shared by the OpenCL grid kernel, the native "cpu" backend and the normal
// estimation; the search itself is fpps_grid_nearest in fpps_grid_search.h.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cloud/kernel_math.h"
#include "cloud/point_box.h"
#include "fpps/point_cloud.h"

namespace fpps {

struct TargetGrid {
  float origin[3] = {0, 0, 0};
  float cell = 0, inv_cell = 0;      // along y and z
  float cell_x = 0, inv_cell_x = 0;  // along x: split_x times finer
  int split_x = 1;
  float slack = 0;  // float round-off of cell coordinates and faces, bounded (m)
  int reach = 1;    // cells searched on each side: cell = r / reach (a little more)
  int dims[3] = {0, 0, 0};
  std::uint32_t seg_mask = 0;             // 0: dense segment table
  std::vector<std::uint32_t> seg_table;   // two words a slot (fpps_grid_search.h); dense or hashed
  std::vector<std::uint64_t> seg_keys;    // hash only: slot -> packed key (one dummy entry when dense)
  std::size_t segments = 0;               // occupied row segments
  std::vector<std::uint32_t> span_start;  // per segment, cell x -> first sorted point at or after x; then its end
  std::vector<float> x, y, z;             // target sorted by cell
  std::vector<int> original;              // sorted position -> index in the given cloud
  // Points left out as repeats of a position a lower index holds (see
  // buildDensityGrid): (index, that lower index), in index order.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> repeats;
  std::uint32_t most_in_cell = 0;              // points in the fullest cell
  double radius = 0;                           // the max distance it was built for
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // the target's bounding box
  double build_ms = 0;

  std::size_t occupied_cells = 0;  // cubes of cell^3 (split_x cells along x each) with points
  double extent() const;           // the largest |coordinate| of the target (m), from its box
  std::size_t bytes() const;
  std::string describe() const;
  kernel::fpps_grid view() const;  // what the shared search reads
  PointCloud points() const;       // the target, in its given order (repeats included)
  std::size_t givenPoints() const { return original.size() + repeats.size(); }
};

// Entries the dense segment table may have before the hash is used.
constexpr std::size_t kDenseSegmentLimit = std::size_t(1) << 22;
// Most bytes a grid may take; larger requests throw std::length_error.
constexpr std::size_t kGridMemoryLimit = std::size_t(2) << 30;

// Throws std::invalid_argument for a non-finite or non-positive radius and
// std::length_error when the grid would exceed the memory limit or the
// 2^21-cells-per-axis key range (callers fall back to brute force).
// `recycled` lends its arrays' memory (a grid being replaced).
// A grid's arrays to build the next one in, unless another holder (normal
// estimation) still reads it; `grid` is left empty.
TargetGrid recycle(std::shared_ptr<const TargetGrid>& grid);

// Reach 2: the fastest on KITTI scans and local maps alike (fewer cells a
// query visits; the same answers at any reach; docs/performance.md#tuning-choices).
constexpr int kDefaultReach = 2;
TargetGrid buildTargetGrid(const PointCloud& target, double radius, int reach = kDefaultReach,
                           TargetGrid recycled = {});

// A grid whose cells suit the target's density: built at `reach` (the
// last target's, or kDefaultReach), then rebuilt once at the reach
// densityReach names when that differs. densityReach: finer cells (the
// least reach up to kMaxReach at which they would hold at most
// kCrowdedCell points) when the occupied cells hold more than that; coarser
// ones (the least reach with at most half that) only when one step coarser
// would still hold at most half that; else the grid's own. A surface's
// points per cell go with the square of the cell's edge. Then a query in a
// dense cloud scans a few points per cell, not hundreds (merged scans choose
// finer cells, a single scan or a local map reach 2: docs/performance.md#tuning-choices).
constexpr int kMaxReach = 4;
constexpr double kCrowdedCell = 24;
int densityReach(const TargetGrid& grid);
// Also: where a cell holds more than kRepeatCheck points, points at one
// position (the same bits) are kept once, under their lowest index, the one
// an exact search with ties to the lowest index finds: the same answers,
// without scanning a stack of repeats (an organized cloud's (0, 0, 0) returns).
constexpr std::uint32_t kRepeatCheck = 2 * std::uint32_t(kCrowdedCell);
TargetGrid buildDensityGrid(const PointCloud& target, double radius, int reach = kDefaultReach,
                            TargetGrid recycled = {});

// The cell edge of a grid for (radius, reach) over points within `extent`
// of the origin: r / reach and a little more, by more than float round-off
// of cell coordinates, never under 2e-6 of the extent. The same for (r, k)
// and (r / k, 1): one grid can serve a search and the normals.
float gridCell(double radius, int reach, double extent);
// Whether `grid`, built from some cloud, is the very grid buildTargetGrid
// would build from that cloud for (radius, reach) (not one without repeats).
bool sameGrid(const TargetGrid& grid, double radius, int reach);

// The first reach to build a grid for `radius` at: that of `same`, the
// last grid for this radius (a recycled one keeps its radius and reach),
// else the one densityReach would choose from the points `other`'s cells
// hold (a grid of the same target or the last, at another distance), else
// kDefaultReach. Odometry's coarse and fine grids take turns: each guessed
// from the other's reach was built twice.
int reachGuess(double radius, const TargetGrid& same, const TargetGrid* other);

// A target model's grid (TargetModel::grid): for an exact search within
// sqrt(max_squared_distance) of `target`, at `reach` first (the last
// target's density, a guess), in `memory`'s arrays; null with `why` set
// where none can serve (no finite distance, or too large).
std::shared_ptr<const TargetGrid> searchGridFor(const PointCloud& target, double max_squared_distance, int reach,
                                                TargetGrid memory, std::string& why);

// Keeps `grid`, the one a backend searches with, fit for an exact search
// within sqrt(max_squared_distance) of `target`: the model's grid where it
// was built for that distance, else one of its own (recycling the memory of
// its last own one). Reused, Rebuilt (another grid: callers reset what refers
// to sorted positions), or Unusable with `why` set (no finite distance, or
// too large: callers fall back to another search and report `why`).
// `target` is read only to build one.
enum class GridState { Reused, Rebuilt, Unusable };
GridState ensureGrid(std::shared_ptr<const TargetGrid>& grid, const std::shared_ptr<const TargetGrid>& model,
                     const PointCloud& target, double max_squared_distance, std::string& why);

}  // namespace fpps
