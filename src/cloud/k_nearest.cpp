#include "cloud/k_nearest.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cloud/kernel_math.h"
#include "cloud/point_box.h"

namespace fpps {
namespace {

constexpr std::uint32_t kNone = 0xffffffffu;

// A surface's points per cell go with the square of the cell's edge: one
// grid at a guess, then one at the edge its occupancy calls for. (Cells are
// never under 2e-6 of the extent, so the grid's axis limit holds.)
TargetGrid gridForNeighbors(const PointCloud& cloud, std::size_t k, const PointBox& box) {
  double extent = 0;
  for (int a = 0; a < 3; ++a) extent = std::max(extent, double(box.hi[a]) - double(box.lo[a]));
  const double guess = std::max(extent / std::cbrt(double(cloud.size())), 1e-6 * std::max(extent, 1e-3));
  TargetGrid grid = buildTargetGrid(cloud, guess, 1);
  const double wanted = std::max(1.0, kPointsPerCellPerNeighbor * double(k));
  const double held = double(cloud.size()) / double(std::max<std::size_t>(grid.occupied_cells, 1));
  const double scale = std::sqrt(wanted / held);
  if (scale > 0.8 && scale < 1.25) return grid;
  return buildTargetGrid(cloud, double(grid.cell) * scale, 1, std::move(grid));
}

// The points of a block of cells (one cell's neighbourhood), as search keys' sources.
struct Block {
  std::vector<float> x, y, z;
  std::vector<std::uint32_t> original;
  std::vector<std::uint32_t> bits;  // a query's distances to them
  std::vector<std::uint32_t> near;  // those within its bound
  std::vector<std::uint64_t> keys;  // its k best
  void clear() { x.clear(), y.clear(), z.clear(), original.clear(); }
};

// Every point of the cells within one cell of c across (y, z) and split_x
// cells along x: the block whose faces lie a whole cell beyond c's own.
void gatherBlock(const kernel::fpps_grid& g, const int* c, Block& b) {
  b.clear();
  const int x0 = std::max(c[0] - g.split_x, 0), x1 = c[0] + g.split_x;
  for (int iz = c[2] - 1; iz <= c[2] + 1; ++iz)
    for (int iy = c[1] - 1; iy <= c[1] + 1; ++iy)
      for (int block = x0 >> FPPS_SEGMENT_BITS; block <= x1 >> FPPS_SEGMENT_BITS; ++block) {
        std::uint32_t begin, end;
        kernel::fpps_segment_span(&g, iy, iz, block, x0, x1, &begin, &end);
        b.x.insert(b.x.end(), g.tx + begin, g.tx + end);
        b.y.insert(b.y.end(), g.ty + begin, g.ty + end);
        b.z.insert(b.z.end(), g.tz + begin, g.tz + end);
        b.original.insert(b.original.end(), g.original + begin, g.original + end);
      }
}

// The squared distance (its bits: non-negative floats order as their bits)
// of each block point from s, fpps_distance2's.
FPPS_SPAN_FN void blockDistances(const float* s, const float* x, const float* y, const float* z, std::size_t n,
                                 std::uint32_t* bits) {
  const float sx = s[0], sy = s[1], sz = s[2];
  for (std::size_t j = 0; j < n; ++j) {
    const float dx = sx - x[j], dy = sy - y[j], dz = sz - z[j];
    bits[j] = kernel::fpps_bit_cast<std::uint32_t>(dx * dx + dy * dy + dz * dz);
  }
}

// How many block points lie at most `limit` away (bits), in a loop that vectorises.
FPPS_SPAN_FN std::size_t countWithin(const std::uint32_t* bits, std::size_t n, std::uint32_t limit) {
  std::size_t m = 0;
  for (std::size_t j = 0; j < n; ++j) m += bits[j] <= limit;
  return m;
}

// The block points at most `limit` away (bits), packed to the front of
// `near` without a branch; returns how many.
std::size_t within(const std::uint32_t* bits, std::size_t n, std::uint32_t limit, std::uint32_t* near) {
  std::size_t m = 0;
  for (std::size_t j = 0; j < n; ++j) {
    near[m] = std::uint32_t(j);
    m += bits[j] <= limit;
  }
  return m;
}

// A distance (bits) within which at least k of the n >= k block points lie,
// and not many more than k where a few counts can tell: the last query's
// k-th first (a neighbour's is close), then halving between that and the
// bound from it (or everything). Any such limit gives the same answer.
std::uint32_t limitFor(const std::uint32_t* bits, std::size_t n, std::size_t k, std::uint32_t guess,
                       std::uint32_t bound) {
  std::uint32_t lo = 0, hi = bound;
  std::size_t held = countWithin(bits, n, hi);
  if (held < k) hi = 0xffffffffu, held = n;
  if (guess < hi) {
    const std::size_t c = countWithin(bits, n, guess);
    if (c >= k)
      hi = guess, held = c;
    else
      lo = guess;
  }
  for (int step = 0; step < 4 && held > 2 * k && hi - lo > 1; ++step) {
    const std::uint32_t mid = lo + (hi - lo) / 2;
    const std::size_t c = countWithin(bits, n, mid);
    if (c >= k)
      hi = mid, held = c;
    else
      lo = mid;
  }
  return hi;
}

// The k least keys (distance bits, original index: ordered as (distance,
// index), the tie rule) of the block points at most `limit` away, ascending
// in best; returns how many. A key enters by insertion; once there are k,
// the k-th bounds the rest.
std::size_t leastKeys(Block& b, std::uint32_t limit, std::size_t k, std::uint64_t* best) {
  const std::size_t m = within(b.bits.data(), b.bits.size(), limit, b.near.data());
  std::size_t count = 0;
  std::uint64_t bar = ~std::uint64_t(0);
  for (std::size_t i = 0; i < m; ++i) {
    const std::uint32_t j = b.near[i];
    const std::uint64_t key = std::uint64_t(b.bits[j]) << 32 | b.original[j];
    if (key > bar) continue;
    std::size_t at = count < k ? count++ : k - 1;
    for (; at > 0 && best[at - 1] > key; --at) best[at] = best[at - 1];
    best[at] = key;
    if (count == k) bar = best[k - 1];
  }
  return count;
}

// The last query a thread answered: its point and its k-th distance, a
// guess at the next one's, and with the step between them a bound (the
// triangle inequality: its k lie within that distance plus the step).
struct LastQuery {
  const float* point = nullptr;
  float kth = 0;  // m
  std::uint32_t guess() const { return point ? kernel::fpps_bit_cast<std::uint32_t>(kth * kth) : 0; }
  std::uint32_t bound(const float* s) const {
    if (!point) return 0x7f800000u;  // +inf: every finite distance
    const float step = std::sqrt(kernel::fpps_distance2(s, point[0], point[1], point[2]));
    const float r = (kth + step) * 1.0001f;
    return kernel::fpps_bit_cast<std::uint32_t>(r * r);
  }
};

// The k nearest of s: its cell's block's, when they are provably the k
// nearest of all (every point beyond the block, the shells 0 and 1 of
// fpps_grid_knearest, is farther than the k-th), else those continued by the
// shells from 2 on. `gap`: s's distance to its own cell's nearest face.
// Rows of k: d2, index.
void nearestOf(const float* s, float gap, const kernel::fpps_grid& g, Block& b, int k, LastQuery& last, float* d2,
               std::uint32_t* index) {
  const std::size_t n = b.x.size(), kk = std::size_t(k);
  b.bits.resize(n);
  b.near.resize(n);
  b.keys.resize(kk);
  blockDistances(s, b.x.data(), b.y.data(), b.z.data(), n, b.bits.data());
  const std::uint32_t limit = n >= kk ? limitFor(b.bits.data(), n, kk, last.guess(), last.bound(s)) : 0xffffffffu;
  const std::size_t count = leastKeys(b, limit, kk, b.keys.data());
  for (std::size_t j = 0; j < count; ++j) {
    d2[j] = kernel::fpps_bit_cast<float>(std::uint32_t(b.keys[j] >> 32));
    index[j] = std::uint32_t(b.keys[j]);
  }
  const float beyond = gap + g.cell - g.slack;
  if (count < kk || !(beyond > 0 && d2[kk - 1] < beyond * beyond * 0.99999f))
    // (index's words as int: the same bits, all non-negative)
    kernel::fpps_grid_knearest_from(s, &g, k, d2, reinterpret_cast<int*>(index), int(count), 2);
  last = {s, std::sqrt(d2[kk - 1])};
}

}  // namespace

KNearestSearch::KNearestSearch(const PointCloud& cloud, int k) : cloud_(&cloud) {
  if (k < 1) throw std::invalid_argument("fpps: a k-nearest search needs k >= 1 (got " + std::to_string(k) + ")");
  if (cloud.empty()) throw std::invalid_argument("fpps: a k-nearest search needs points (the cloud is empty)");
  const PointBox box = pointBox(cloud);
  if (!std::isfinite(box.probe))
    throw std::invalid_argument("fpps: a k-nearest search needs finite points (the cloud has NaN or inf)");
  k_ = std::min(std::size_t(k), cloud.size());
  grid_ = gridForNeighbors(cloud, k_, box);
  rank_.resize(cloud.size());
  for (std::size_t j = 0; j < grid_.original.size(); ++j) rank_[std::size_t(grid_.original[j])] = std::uint32_t(j);
}

std::vector<std::uint32_t> KNearestSearch::inGridOrder(const std::vector<std::uint32_t>& queries) const {
  // A counting sort by grid position (repeated queries chained): queries of
  // one cell come together and share its block.
  std::vector<std::uint32_t> first(rank_.size(), kNone), next(queries.size(), kNone), order;
  for (std::size_t q = queries.size(); q-- > 0;) {
    std::uint32_t& head = first[rank_[queries[q]]];
    next[q] = head;
    head = std::uint32_t(q);
  }
  order.reserve(queries.size());
  for (std::uint32_t head : first)
    for (std::uint32_t q = head; q != kNone; q = next[q]) order.push_back(q);
  return order;
}

void KNearestSearch::search(const std::vector<std::uint32_t>& queries, int threads, std::vector<std::uint32_t>& index,
                            std::vector<float>& d2) const {
  for (std::uint32_t q : queries)
    if (q >= rank_.size()) throw std::out_of_range("fpps: a k-nearest query names no point of the cloud");
  index.resize(queries.size() * k_);
  d2.resize(queries.size() * k_);
  const kernel::fpps_grid view = grid_.view();
  const std::vector<std::uint32_t> order = inGridOrder(queries);
  // Each query's point (the grid's sorted copy: read in order), its cell and
  // its gap to the cell's faces; then the runs of queries in one cell, each
  // gathering its block once.
  const long queried = long(order.size());
  std::vector<std::array<float, 3>> points(order.size());
  std::vector<std::array<int, 3>> cells(order.size());
  std::vector<float> gaps(order.size());
#pragma omp parallel for schedule(static) num_threads(threads) if (queried > 4096)
  for (long r = 0; r < queried; ++r) {
    const std::size_t at = rank_[queries[order[std::size_t(r)]]];
    float* p = points[std::size_t(r)].data();
    p[0] = grid_.x[at], p[1] = grid_.y[at], p[2] = grid_.z[at];
    float lo[3], hi[3];
    kernel::fpps_locate(p, &view, cells[std::size_t(r)].data(), lo, hi);
    gaps[std::size_t(r)] = std::min({lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]});
  }
  std::vector<std::size_t> runs{0};
  for (std::size_t r = 1; r < order.size(); ++r)
    if (cells[r] != cells[r - 1]) runs.push_back(r);
  runs.push_back(order.size());
  const long n = long(runs.size()) - 1;
#pragma omp parallel num_threads(threads) if (order.size() > 64)
  {
    Block block;
    LastQuery last;
#pragma omp for schedule(dynamic, 16)
    for (long run = 0; run < n; ++run) {
      const std::size_t from = runs[std::size_t(run)], to = runs[std::size_t(run) + 1];
      gatherBlock(view, cells[from].data(), block);
      for (std::size_t r = from; r < to; ++r) {
        const std::size_t row = order[r] * k_;
        nearestOf(points[r].data(), gaps[r], view, block, int(k_), last, d2.data() + row, index.data() + row);
      }
    }
  }
}

}  // namespace fpps
