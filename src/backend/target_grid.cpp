#include "backend/target_grid.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "backend/kernel_math.h"

namespace fpps {

std::size_t TargetGrid::bytes() const {
  return lookup.size() * sizeof(int) + keys.size() * sizeof(std::uint64_t) + cell_begin.size() * 4 +
         (x.size() * 3) * sizeof(float) + original.size() * sizeof(int);
}

std::string TargetGrid::describe() const {
  return "grid " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
         " cells of " + std::to_string(cell) + " m (reach " + std::to_string(reach) + "), " +
         std::to_string(occupiedCells()) + " occupied, " + (hash_mask ? "hashed" : "dense") + ", " +
         std::to_string(bytes() >> 10) + " KiB";
}

TargetGrid buildTargetGrid(const PointCloud& target, double radius, int reach) {
  const auto start = std::chrono::steady_clock::now();
  if (!(radius > 0) || !std::isfinite(radius))
    throw std::invalid_argument("fpps: a grid needs a finite, positive max correspondence distance");
  if (target.empty()) throw std::invalid_argument("fpps: target cloud is empty");
  TargetGrid g;
  g.radius = radius;
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = target.data()[a];
  for (std::size_t i = 0; i < target.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], target.data()[4 * i + a]);
      hi[a] = std::max(hi[a], target.data()[4 * i + a]);
    }
  double extent = 0;
  for (int a = 0; a < 3; ++a) extent = std::max({extent, std::fabs(double(lo[a])), std::fabs(double(hi[a]))});
  // A little larger than r, by more than float round-off of cell coordinates,
  // so a target within r is never two cells away.
  if (reach < 1 || reach > 4) throw std::invalid_argument("fpps: grid reach must be 1 to 4 cells");
  g.reach = reach;
  // reach cells must span a little more than r, by more than float round-off
  // of cell coordinates; and no cell is under 2e-6 of the extent, which keeps
  // round-off within the search's slack of an eighth of a cell.
  g.cell = float(std::max((radius + std::max(1e-4 * radius, 1e-6 * extent)) / reach, 2e-6 * extent));
  g.inv_cell = 1.0f / g.cell;
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = lo[a] - g.cell;  // one empty cell of margin below
    const double n = std::floor((double(hi[a]) - g.origin[a]) / g.cell) + 2;
    if (n > double(1 << 21))
      throw std::length_error("fpps: grid would need " + std::to_string(n) + " cells along an axis (over 2^21)");
    g.dims[a] = int(n);
    cells = (cells > std::numeric_limits<std::size_t>::max() / std::size_t(n)) ? std::numeric_limits<std::size_t>::max()
                                                                               : cells * std::size_t(n);
  }

  const std::size_t n = target.size();
  const bool dense = cells <= kDenseCellLimit;
  std::size_t slots = 1;
  while (!dense && slots < 2 * n) slots <<= 1;
  const std::size_t table = dense ? cells : slots;
  const std::size_t need = table * (sizeof(int) + (dense ? 0 : 8)) + n * 24;
  if (need > kGridMemoryLimit)
    throw std::length_error("fpps: grid would need " + std::to_string(need >> 20) + " MiB (limit " +
                            std::to_string(kGridMemoryLimit >> 20) + " MiB)");

  // Cell of each point, with the kernels' arithmetic. Dense grids order cells
  // by their linear index, hashed ones by packed key.
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = kernel::fpps_cell_coord(target.data()[4 * i + a], g.origin[a], g.inv_cell);
    key[i] =
        dense ? (std::uint64_t(c[2]) * g.dims[1] + c[1]) * g.dims[0] + c[0] : kernel::fpps_cell_key(c[0], c[1], c[2]);
  }
  // Stable order by cell: a counting sort over the dense table, else a sort.
  std::vector<std::uint32_t> order(n);
  if (dense) {
    std::vector<std::uint32_t> start_of(cells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++start_of[key[i] + 1];
    for (std::size_t c = 0; c < cells; ++c) start_of[c + 1] += start_of[c];
    for (std::size_t i = 0; i < n; ++i) order[start_of[key[i]]++] = std::uint32_t(i);
  } else {
    for (std::size_t i = 0; i < n; ++i) order[i] = std::uint32_t(i);
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  }

  g.hash_mask = dense ? 0 : std::uint32_t(slots - 1);
  g.lookup.assign(table, -1);
  g.keys.assign(dense ? 1 : slots, dense ? 0 : kernel::FPPS_GRID_EMPTY_KEY_VALUE);
  g.x.resize(n);
  g.y.resize(n);
  g.z.resize(n);
  g.original.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint32_t i = order[j];
    if (j == 0 || key[i] != key[order[j - 1]]) {  // a new occupied cell
      const int c = int(g.cell_begin.size());
      g.cell_begin.push_back(std::uint32_t(j));
      if (dense) {
        g.lookup[key[i]] = c;
      } else {
        std::uint32_t slot = kernel::fpps_hash(key[i]) & g.hash_mask;
        while (g.keys[slot] != kernel::FPPS_GRID_EMPTY_KEY_VALUE) slot = (slot + 1) & g.hash_mask;
        g.keys[slot] = key[i];
        g.lookup[slot] = c;
      }
    }
    g.x[j] = target.data()[4 * i];
    g.y[j] = target.data()[4 * i + 1];
    g.z[j] = target.data()[4 * i + 2];
    g.original[j] = int(i);
  }
  g.cell_begin.push_back(std::uint32_t(n));
  g.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return g;
}

std::vector<std::uint32_t> spatialOrder(const PointCloud& points) {
  const std::size_t n = points.size();
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      const float v = points.data()[4 * i + a];
      lo[a] = i ? std::min(lo[a], v) : v;
      hi[a] = i ? std::max(hi[a], v) : v;
    }
  auto spread = [](std::uint64_t v) {  // 21 bits -> every third bit
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    return (v | v << 2) & 0x1249249249249249ULL;
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const float t = hi[a] > lo[a] ? (points.data()[4 * i + a] - lo[a]) / (hi[a] - lo[a]) : 0.0f;
      code |= spread(std::uint64_t(t * 2097151.0f)) << a;
    }
    keyed[i] = {code, std::uint32_t(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  return order;
}

GridState ensureGrid(std::unique_ptr<TargetGrid>& grid, const PointCloud& target, double max_squared_distance,
                     std::string& why) {
  if (!std::isfinite(max_squared_distance) || max_squared_distance >= 1e300) {
    why = "no finite max distance";
    return GridState::Unusable;
  }
  const double r = std::sqrt(max_squared_distance);
  if (grid && grid->radius == r) return GridState::Reused;
  try {
    grid = std::make_unique<TargetGrid>(buildTargetGrid(target, r));
    return GridState::Rebuilt;
  } catch (const std::length_error& e) {
    why = e.what();
    grid.reset();
    return GridState::Unusable;
  }
}

}  // namespace fpps
