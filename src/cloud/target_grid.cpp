#include "cloud/target_grid.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "cloud/kernel_math.h"
#include "cloud/for_each_part.h"
#include "cloud/radix_sort.h"
#ifdef _OPENMP
#include <omp.h>
#endif

namespace fpps {

double TargetGrid::extent() const {
  double e = 0;
  for (int a = 0; a < 3; ++a) e = std::max({e, std::fabs(double(lo[a])), std::fabs(double(hi[a]))});
  return e;
}

std::size_t TargetGrid::bytes() const {
  return seg_table.size() * 4 + seg_keys.size() * sizeof(std::uint64_t) + span_start.size() * 4 +
         x.size() * 3 * sizeof(float) + original.size() * sizeof(int);
}

std::string TargetGrid::describe() const {
  return "grid " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
         " cells of " + std::to_string(cell_x) + " x " + std::to_string(cell) + " x " + std::to_string(cell) +
         " m (reach " + std::to_string(reach) + "), " + std::to_string(occupied_cells) + " occupied in " +
         std::to_string(segments) + " row segments, " + (seg_mask ? "hashed" : "dense") + " table, " +
         std::to_string(bytes() >> 10) + " KiB";
}

kernel::fpps_grid TargetGrid::view() const {
  kernel::fpps_grid g{};
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = origin[a];
    g.dims[a] = dims[a];
  }
  g.cell = cell;
  g.inv_cell = inv_cell;
  g.cell_x = cell_x;
  g.inv_cell_x = inv_cell_x;
  g.split_x = split_x;
  g.slack = slack;
  g.seg_mask = seg_mask;
  g.seg_table = seg_table.data();
  g.seg_keys = seg_keys.data();
  g.span_start = span_start.data();
  g.tx = x.data();
  g.ty = y.data();
  g.tz = z.data();
  g.original = original.data();
  return g;
}

PointCloud TargetGrid::points() const {
  std::vector<float> xyzw(4 * givenPoints(), 1.0f);
  for (std::size_t j = 0; j < original.size(); ++j) {
    float* p = xyzw.data() + 4 * std::size_t(original[j]);
    p[0] = x[j];
    p[1] = y[j];
    p[2] = z[j];
  }
  for (const auto& [index, held_by] : repeats)  // in index order: a lower index is already in place
    std::copy_n(xyzw.data() + 4 * std::size_t(held_by), 3, xyzw.data() + 4 * std::size_t(index));
  return PointCloud::fromBuffer(xyzw.data(), givenPoints(), 4);
}

namespace {
// Working arrays of a build, kept per thread so that building a grid per
// scan (odometry) does not fault in fresh pages each time.
struct Scratch {
  std::vector<std::uint32_t> seen_seg, segment_id, entry, starts;
  std::vector<std::uint64_t> items, seg_key, seen_key;
  RadixScratch radix;
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

void checkBuildInputs(const PointCloud& target, double radius, int reach) {
  if (!(radius > 0) || !std::isfinite(radius))
    throw std::invalid_argument("fpps: a grid needs a finite, positive max correspondence distance");
  if (target.empty()) throw std::invalid_argument("fpps: target cloud is empty");
  if (reach < 1 || reach > 4) throw std::invalid_argument("fpps: grid reach must be 1 to 4 cells");
  if (target.size() >= std::size_t(FPPS_NO_INDEX)) throw std::length_error("fpps: a grid holds under 2^31 points");
}

// Cell edges (finer along x while floats resolve it and an axis keeps under
// 2^21 cells), origin, dimensions and the round-off slack, from the box.
void sizeCells(TargetGrid& g, const PointBox& box, double radius, int reach) {
  std::copy_n(box.lo, 3, g.lo), std::copy_n(box.hi, 3, g.hi);
  const float *lo = g.lo, *hi = g.hi;
  const double extent = g.extent();
  g.cell = gridCell(radius, reach, extent);
  g.inv_cell = 1.0f / g.cell;
  g.split_x = FPPS_X_SPLIT;
  while (g.split_x > 1 && (g.cell / g.split_x < 2e-6 * extent ||
                           (double(hi[0]) - (lo[0] - g.cell)) / (g.cell / g.split_x) + 2 > double(1 << 21)))
    g.split_x /= 2;
  g.cell_x = g.cell / float(g.split_x);  // exact: a power of two
  g.inv_cell_x = g.inv_cell * float(g.split_x);
  double span = 0;
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = lo[a] - g.cell;  // one empty cell of margin below
    const double cell = a ? g.cell : g.cell_x;
    const double cells = std::floor((double(hi[a]) - g.origin[a]) / cell) + 2;
    if (cells > double(1 << 21))
      throw std::length_error("fpps: grid would need " + std::to_string(cells) + " cells along an axis (over 2^21)");
    g.dims[a] = int(cells);
    span = std::max(span, cells * cell);
  }
  // A cell coordinate (x - origin) / cell and a face origin + c * cell are
  // each a few roundings of magnitudes up to the extent or the grid's span:
  // relative error ~2^-24 each, so a point can seem up to ~2e-7 x (extent +
  // span) outside its cell. Bounds subtract ten times that.
  g.slack = float(2e-6 * (extent + span) + 1e-6 * g.cell_x);
}

// Row segments (FPPS_SEGMENT cells of a row) and whether their table is
// dense (indexed by segment number) or a hash of the occupied ones.
struct SegmentLayout {
  std::size_t blocks, table;  // segments a row; in all
  bool dense;
};
SegmentLayout segmentLayout(const TargetGrid& g, std::size_t n) {
  SegmentLayout s;
  s.blocks = std::size_t(g.dims[0] + FPPS_SEGMENT - 1) >> FPPS_SEGMENT_BITS;
  s.table = std::size_t(g.dims[1]) * std::size_t(g.dims[2]) * s.blocks;
  s.dense = s.table <= kDenseSegmentLimit;
  const std::size_t need = (s.dense ? s.table * 8 : 0) + n * 64;
  if (need > kGridMemoryLimit)
    throw std::length_error("fpps: grid would need " + std::to_string(need >> 20) + " MiB (limit " +
                            std::to_string(kGridMemoryLimit >> 20) + " MiB)");
  return s;
}

// Points [from, to)'s sort keys in the dense grid g (`blocks` segments a
// row): segment (z, y, x block) then x within it in the high word (at most
// 2^22 segments: it fits), the index in the low. Cloned for AVX2: the loop
// vectorises, 8 points a step.
FPPS_SPAN_FN void denseKeys(const TargetGrid& g, std::uint32_t blocks, const float* p, std::size_t from, std::size_t to,
                            std::uint64_t* items) {
  const float ox = g.origin[0], oy = g.origin[1], oz = g.origin[2], ix = g.inv_cell_x, iyz = g.inv_cell;
  const std::uint32_t rows = std::uint32_t(g.dims[1]);
  for (std::size_t i = from; i < to; ++i) {
    const std::uint32_t cx = std::uint32_t(kernel::fpps_cell_coord(p[4 * i], ox, ix));
    const std::uint32_t cy = std::uint32_t(kernel::fpps_cell_coord(p[4 * i + 1], oy, iyz));
    const std::uint32_t cz = std::uint32_t(kernel::fpps_cell_coord(p[4 * i + 2], oz, iyz));
    const std::uint32_t segment = (cz * rows + cy) * blocks + (cx >> FPPS_SEGMENT_BITS);
    const std::uint32_t high = segment << FPPS_SEGMENT_BITS | (cx & (FPPS_SEGMENT - 1));
    items[i] = std::uint64_t(high) << 32 | std::uint64_t(std::uint32_t(i));
  }
}

// The same keys where the table is hashed: segments numbered in order of
// appearance, their packed keys in w.seg_key.
void hashedKeys(const TargetGrid& g, const float* p, std::size_t n, Scratch& w) {
  std::size_t slots = 16;
  while (slots < 2 * n) slots <<= 1;
  w.seen_key.assign(slots, kernel::FPPS_GRID_EMPTY_KEY_VALUE);
  w.seen_seg.resize(slots);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = kernel::fpps_cell_coord(p[4 * i + a], g.origin[a], a ? g.inv_cell : g.inv_cell_x);
    const std::uint64_t key = kernel::fpps_segment_key(c[1], c[2], c[0] >> FPPS_SEGMENT_BITS);
    std::uint32_t slot = kernel::fpps_hash(key) & std::uint32_t(slots - 1);
    while (w.seen_key[slot] != key && w.seen_key[slot] != kernel::FPPS_GRID_EMPTY_KEY_VALUE)
      slot = (slot + 1) & std::uint32_t(slots - 1);
    if (w.seen_key[slot] != key) {
      w.seen_key[slot] = key;
      w.seen_seg[slot] = std::uint32_t(w.seg_key.size());
      w.seg_key.push_back(key);
    }
    w.items[i] = (std::uint64_t(w.seen_seg[slot]) << (32 + FPPS_SEGMENT_BITS)) |
                 (std::uint64_t(c[0] & (FPPS_SEGMENT - 1)) << 32) | std::uint64_t(i);
  }
}

int bitsFor(std::uint64_t v) {
  int b = 0;
  while (b < 64 && (v >> b) != 0) ++b;
  return b;
}

std::uint32_t segmentOf(std::uint64_t item) {
  return std::uint32_t(item >> (32 + FPPS_SEGMENT_BITS));
}
int withinX(std::uint64_t item) {
  return int(item >> 32) & (FPPS_SEGMENT - 1);
}

// Each point's cell, with the kernels' arithmetic, as a sort key (its row
// segment times FPPS_SEGMENT plus its x within the segment; the point's
// index in the low word), sorted stably by segment: points of one cell stay
// in index order. Returns the number of occupied segments; w.starts holds
// where each one's points start, and the point count after them.
std::size_t sortBySegment(const TargetGrid& g, const PointCloud& target, const SegmentLayout& layout, Scratch& w) {
  const std::size_t n = target.size();
  const float* p = target.data();
  w.items.resize(n);
  w.seg_key.clear();
  if (layout.dense)
    forEachPart(n, [&](std::size_t from, std::size_t to, int) {
      denseKeys(g, std::uint32_t(layout.blocks), p, from, to, w.items.data());
    });
  else
    hashedKeys(g, p, n, w);
  const std::size_t segment_count = layout.dense ? layout.table : w.seg_key.size();
  if (segment_count >= std::size_t(1) << (32 - FPPS_SEGMENT_BITS))  // a sort key's high word: segment, then x
    throw std::length_error("fpps: grid would need " + std::to_string(segment_count) + " row segments");
  // One pass for up to 2^16 segments (a KITTI scan has ~2^15, few of them
  // occupied: few write streams), not two. The cells within a segment are
  // ordered later, by a counting sort of its own (gatherCells).
  const bool counted = radixSortByHigh(w.items, bitsFor(segment_count), w.radix, FPPS_SEGMENT_BITS, 16);
  // Where each occupied segment's points start: from the sort's counts when
  // it sorted by whole segment numbers, else by a branch-free pass.
  std::vector<std::uint32_t>& begins = w.starts;
  begins.resize(n + 1);
  std::size_t occupied = 0;
  if (counted) {
    const std::vector<std::uint32_t>& start = w.radix.bucket_start;
    for (std::size_t b = 0; b + 1 < start.size(); ++b) {
      begins[occupied] = start[b];
      occupied += start[b + 1] != start[b] ? 1 : 0;
    }
  } else {
    for (std::size_t j = 0; j < n; ++j) {
      begins[occupied] = std::uint32_t(j);
      occupied += j == 0 || segmentOf(w.items[j]) != segmentOf(w.items[j - 1]) ? 1 : 0;
    }
  }
  begins[occupied] = std::uint32_t(n);
  return occupied;
}

// Per occupied segment: its number (w.segment_id) and its two table words
// (w.entry: the first of its span starts; its first cell's x, and cells to
// its last, << 24). Returns the span starts all segments need.
std::uint32_t describeSegments(std::size_t occupied, const SegmentLayout& layout, Scratch& w) {
  w.segment_id.resize(occupied);
  w.entry.resize(2 * occupied);
  const std::vector<std::uint32_t>& begins = w.starts;
  const long segments = long(occupied);
#pragma omp parallel for schedule(static) if (w.items.size() > 50000)
  for (long q = 0; q < segments; ++q) {
    int first = FPPS_SEGMENT, last = -1;
    for (std::uint32_t j = begins[std::size_t(q)]; j < begins[std::size_t(q) + 1]; ++j) {
      first = std::min(first, withinX(w.items[j]));
      last = std::max(last, withinX(w.items[j]));
    }
    const std::uint32_t segment = segmentOf(w.items[begins[std::size_t(q)]]);
    const std::uint32_t x_base = std::uint32_t(layout.dense ? segment % layout.blocks : w.seg_key[segment] & 0x1fffffu)
                                 << FPPS_SEGMENT_BITS;
    w.segment_id[std::size_t(q)] = segment;
    w.entry[2 * std::size_t(q)] = std::uint32_t(last - first + 1);  // for now: its cells, to be turned into a run
    w.entry[2 * std::size_t(q) + 1] = (x_base + std::uint32_t(first)) | std::uint32_t(last - first) << 24;
  }
  std::uint32_t runs = 0;  // a segment's span starts: one per cell, and its end
  for (std::size_t q = 0; q < occupied; ++q) runs += std::exchange(w.entry[2 * q], runs) + 1;
  return runs;
}

// The sorted points (coordinates padded for the normals' lanes:
// fpps_point_normal reads up to FPPS_LANES - 1 past a span, and adds zeros
// for them) and every cell's start (empty cells point at the next occupied
// one), segment by segment, each ordering its cells by a counting sort.
// Also counts occupied cubes and the fullest cell.
void gatherCells(TargetGrid& g, const PointCloud& target, const Scratch& w) {
  const std::size_t n = target.size();
  const float* p = target.data();
  for (auto* v : {&g.x, &g.y, &g.z}) {  // (resized, not refilled: every point is written below)
    v->resize(n + FPPS_LANES);
    std::fill(v->begin() + std::ptrdiff_t(n), v->end(), 0.0f);
  }
  g.original.resize(n);
  const std::vector<std::uint32_t>& begins = w.starts;
  const long segments = long(w.segment_id.size());
  std::size_t cells = 0;
  std::uint32_t most = 0;
#pragma omp parallel for schedule(static) reduction(+ : cells) reduction(max : most) if (n > 50000)
  for (long q = 0; q < segments; ++q) {
    const std::uint32_t a = begins[std::size_t(q)], b = begins[std::size_t(q) + 1];
    const std::uint32_t run = w.entry[2 * std::size_t(q)], packed = w.entry[2 * std::size_t(q) + 1];
    const int first = int(packed & (FPPS_SEGMENT - 1)), len = int(packed >> 24) + 1;
    std::uint32_t at[FPPS_SEGMENT];  // per cell: its count, then where its next point goes
    std::fill(at + first, at + first + len, 0u);
    for (std::uint32_t j = a; j < b; ++j) ++at[withinX(w.items[j])];
    std::uint32_t next = a;
    for (int x = first, counted = -1; x < first + len; ++x) {
      // Occupied cells are counted whole (split_x of x's cells each): the density they tell is of cubes.
      most = std::max(most, at[x]);
      cells += at[x] != 0 && x / g.split_x != counted;
      counted = at[x] != 0 ? x / g.split_x : counted;
      g.span_start[run + std::uint32_t(x - first)] = next;
      next += std::exchange(at[x], next);
    }
    g.span_start[run + std::uint32_t(len)] = b;
    for (std::uint32_t j = a; j < b; ++j) {
      const std::size_t i = std::size_t(w.items[j] & 0xffffffffu), to = at[withinX(w.items[j])]++;
      g.x[to] = p[4 * i];
      g.y[to] = p[4 * i + 1];
      g.z[to] = p[4 * i + 2];
      g.original[to] = int(i);
    }
  }
  g.occupied_cells = cells;
  g.most_in_cell = most;
}

// The segment table the search reads: dense by segment number, or a compact
// hash of the occupied segments only.
void writeSegmentTable(TargetGrid& g, const SegmentLayout& layout, const Scratch& w) {
  const auto place = [&](std::size_t slot, std::size_t q) {
    g.seg_table[2 * slot] = w.entry[2 * q];
    g.seg_table[2 * slot + 1] = w.entry[2 * q + 1];
  };
  g.segments = w.segment_id.size();
  if (layout.dense) {
    g.seg_mask = 0;
    g.seg_keys.assign(1, 0);
    g.seg_table.assign(2 * layout.table, FPPS_NO_SEGMENT);
    for (std::size_t q = 0; q < g.segments; ++q) place(w.segment_id[q], q);
    return;
  }
  std::size_t compact = 16;
  while (compact < 2 * g.segments) compact <<= 1;
  g.seg_mask = std::uint32_t(compact - 1);
  g.seg_keys.assign(compact, kernel::FPPS_GRID_EMPTY_KEY_VALUE);
  g.seg_table.assign(2 * compact, FPPS_NO_SEGMENT);
  for (std::size_t q = 0; q < g.segments; ++q) {
    const std::uint64_t key = w.seg_key[w.segment_id[q]];
    std::uint32_t slot = kernel::fpps_hash(key) & g.seg_mask;
    while (g.seg_keys[slot] != kernel::FPPS_GRID_EMPTY_KEY_VALUE) slot = (slot + 1) & g.seg_mask;
    g.seg_keys[slot] = key;
    place(slot, q);
  }
}
}  // namespace

TargetGrid buildTargetGrid(const PointCloud& target, double radius, int reach, TargetGrid recycled) {
  const auto start = std::chrono::steady_clock::now();
  checkBuildInputs(target, radius, reach);
  TargetGrid g = std::move(recycled);  // its arrays' memory, nothing else
  g.seg_table.clear();
  g.seg_keys.clear();
  g.occupied_cells = g.segments = 0;
  g.repeats.clear();
  g.radius = radius;
  g.reach = reach;
  sizeCells(g, pointBox(target), radius, reach);
  const SegmentLayout layout = segmentLayout(g, target.size());
  Scratch& w = scratch();
  const std::size_t occupied = sortBySegment(g, target, layout, w);
  g.span_start.resize(describeSegments(occupied, layout, w));
  gatherCells(g, target, w);
  writeSegmentTable(g, layout, w);
  g.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return g;
}

TargetGrid recycle(std::shared_ptr<const TargetGrid>& grid) {
  // Every grid is made non-const (make_shared<TargetGrid>); its one holder may take its arrays.
  TargetGrid memory = grid && grid.use_count() == 1 ? std::move(const_cast<TargetGrid&>(*grid)) : TargetGrid{};
  grid.reset();
  return memory;
}

int densityReach(const TargetGrid& grid) {
  if (grid.occupied_cells == 0) return grid.reach;
  // Points a cell would hold at reach r, from what the grid's cells hold.
  const double crowd = double(grid.original.size()) / double(grid.occupied_cells);
  const auto at = [&](int r) { return crowd * double(grid.reach * grid.reach) / double(r * r); };
  const auto least = [&](double most) {
    int r = kDefaultReach;
    while (r < kMaxReach && at(r) > most) ++r;
    return r;
  };
  if (at(grid.reach) > kCrowdedCell) return std::max(grid.reach, least(kCrowdedCell));  // crowded: finer cells
  // Coarser only where a cell would still hold at most half as many (no flip-flop between targets alike).
  return grid.reach > kDefaultReach && at(grid.reach - 1) <= kCrowdedCell / 2 ? least(kCrowdedCell / 2) : grid.reach;
}

namespace {

// The repeats in the grid's crowded cells: each point whose position (its
// bits) a lower index of the same cell holds, with that index; in index order.
std::vector<std::pair<std::uint32_t, std::uint32_t>> crowdedRepeats(const TargetGrid& g) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> repeats;
  if (g.most_in_cell <= kRepeatCheck) return repeats;
  const auto bits = [](float v) { return kernel::fpps_bit_cast<std::uint32_t>(v); };
  std::vector<std::array<std::uint32_t, 4>> members;  // x, y, z bits and the index
  // Consecutive span starts bound a cell (or nothing, between segments).
  for (std::size_t k = 0; k + 1 < g.span_start.size(); ++k) {
    const std::uint32_t a = g.span_start[k], b = g.span_start[k + 1];
    if (b - a <= kRepeatCheck) continue;
    members.clear();
    for (std::uint32_t j = a; j < b; ++j)
      members.push_back({bits(g.x[j]), bits(g.y[j]), bits(g.z[j]), std::uint32_t(g.original[j])});
    std::sort(members.begin(), members.end());
    for (std::size_t m = 1; m < members.size(); ++m) {
      const auto& held = members[m - 1];
      if (std::equal(held.begin(), held.begin() + 3, members[m].begin()))
        repeats.push_back(
            {members[m][3], repeats.empty() || repeats.back().first != held[3] ? held[3] : repeats.back().second});
    }
  }
  std::sort(repeats.begin(), repeats.end());
  return repeats;
}

}  // namespace

TargetGrid buildDensityGrid(const PointCloud& target, double radius, int reach, TargetGrid recycled) {
  TargetGrid g = buildTargetGrid(target, radius, reach, std::move(recycled));
  auto repeats = crowdedRepeats(g);
  PointCloud distinct;
  std::vector<std::size_t> kept;
  if (!repeats.empty()) {
    kept.reserve(target.size() - repeats.size());
    for (std::size_t i = 0, r = 0; i < target.size(); ++i)
      if (r < repeats.size() && repeats[r].first == i)
        ++r;
      else
        kept.push_back(i);
    distinct = subset(target, kept);
    g = buildTargetGrid(distinct, radius, reach, std::move(g));
  }
  const PointCloud& cloud = repeats.empty() ? target : distinct;
  const int suits = densityReach(g);
  if (suits != g.reach) g = buildTargetGrid(cloud, radius, suits, std::move(g));
  if (!repeats.empty()) {
    for (int& o : g.original) o = int(kept[std::size_t(o)]);
    g.repeats = std::move(repeats);
  }
  return g;
}

float gridCell(double radius, int reach, double extent) {
  const double r = radius / reach;
  return float(std::max(r + std::max(1e-4 * r, 1e-6 * extent), 2e-6 * extent));
}

bool sameGrid(const TargetGrid& g, double radius, int reach) {
  return g.radius > 0 && g.repeats.empty() && g.cell == gridCell(radius, reach, g.extent());
}

int reachGuess(double radius, const TargetGrid& same, const TargetGrid* other) {
  if (same.radius == radius && same.reach > 0) return same.reach;
  if (!other || !(other->cell > 0) || other->occupied_cells == 0) return kDefaultReach;
  // densityReach's choice from the points other's cubes hold, scaled to these cells.
  const double crowd = double(other->original.size()) / double(other->occupied_cells);
  int r = kDefaultReach;
  while (r < kMaxReach && crowd * std::pow(radius / r / other->cell, 2) > kCrowdedCell) ++r;
  return r;
}

std::shared_ptr<const TargetGrid> searchGridFor(const PointCloud& target, double max_squared_distance, int reach,
                                                TargetGrid memory, std::string& why) {
  if (!std::isfinite(max_squared_distance) || max_squared_distance >= 1e300) {
    why = "no finite max distance";
    return nullptr;
  }
  try {
    return std::make_shared<TargetGrid>(
        buildDensityGrid(target, std::sqrt(max_squared_distance), reach, std::move(memory)));
  } catch (const std::length_error& e) {
    why = e.what();
    return nullptr;
  }
}

GridState ensureGrid(std::shared_ptr<const TargetGrid>& grid, const std::shared_ptr<const TargetGrid>& model,
                     const PointCloud& target, double max_squared_distance, std::string& why) {
  const double r = std::sqrt(max_squared_distance);
  if (grid && grid->radius == r) return GridState::Reused;
  if (model && model->radius == r) {
    grid = model;
    return GridState::Rebuilt;
  }
  const int reach = grid ? grid->reach : model ? model->reach : kDefaultReach;
  if (grid == model) grid.reset();  // the model's is kept by the model
  grid = searchGridFor(target, max_squared_distance, reach, recycle(grid), why);
  return grid ? GridState::Rebuilt : GridState::Unusable;
}

}  // namespace fpps
