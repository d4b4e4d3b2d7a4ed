// The exact grid search (shared by the cpu backend and the OpenCL grid
// kernel): its structure, its hashed mode, its guards and fallbacks.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <random>

#include "backend/cpu_grid_backend.h"
#include "cloud/kernel_math.h"
#include "cloud/point_box.h"
#include "cloud/target_grid.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

using test::randomCloud;

// The same correspondences as FLANN after the motion T, target for target
// (ties go to the lowest index on both), and at least `min_matches` of them.
void expectSameAsFlann(Backend& b, const PointCloud& target, const PointCloud& source, double max_sq,
                       std::size_t min_matches, const Eigen::Matrix4f& T = rigidMotion(0.05, 0.01, 0, {0.05, 0, 0})) {
  auto flann = makeBackend("flann");
  flann->setTarget(target);
  flann->setSource(source);
  b.setTarget(target);
  b.setSource(source);
  const Correspondences a = b.correspondences(T, max_sq), ref = flann->correspondences(T, max_sq);
  ASSERT_EQ(a.size(), ref.size());
  ASSERT_GE(a.size(), min_matches) << "too few matches to compare anything";
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].source_index, ref[i].source_index);
    EXPECT_EQ(a[i].target_index, ref[i].target_index) << "source " << a[i].source_index;
    EXPECT_EQ(a[i].squared_distance, ref[i].squared_distance);
  }
}

void expectCellsPartitionInStableOrder(const PointCloud& t);

// Checks the layout for 5000 points and for 60000 (whose sort splits across threads).
TEST(Grid, CellsPartitionTheTargetInStableOrder) {
  for (std::size_t size : {5000, 60000}) expectCellsPartitionInStableOrder(sampleStreetScene(size, 1, 1));
  const PointCloud t = sampleStreetScene(5000, 1, 1);
  EXPECT_GE(buildTargetGrid(t, 1.0, 2).cell, 0.5f);
  EXPECT_LT(buildTargetGrid(t, 1.0, 2).cell, 0.5001f);
  EXPECT_THROW(buildTargetGrid(t, 1.0, 9), std::invalid_argument);
  EXPECT_THROW(buildTargetGrid(t, 0.0), std::invalid_argument);
  EXPECT_THROW(buildTargetGrid(t, std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_THROW(buildTargetGrid(PointCloud(), 1.0), std::invalid_argument);
}

void expectCellsPartitionInStableOrder(const PointCloud& t) {
  const TargetGrid g = buildTargetGrid(t, 0.5, 1);
  EXPECT_EQ(g.seg_mask, 0u);
  EXPECT_EQ(g.span_start.back(), t.size());
  EXPECT_GT(g.cell, 0.5f);
  EXPECT_LT(g.cell, 0.5001f);
  EXPECT_EQ(g.split_x, FPPS_X_SPLIT) << "finer cells along x";
  EXPECT_EQ(g.cell_x * float(g.split_x), g.cell);
  const kernel::fpps_grid view = g.view();
  std::vector<int> seen(t.size(), 0);
  for (std::size_t i = 0; i < t.size(); ++i) {  // each point lies in the span of its own cell, once
    int c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = kernel::fpps_cell_coord(t.data()[4 * i + a], g.origin[a], a ? g.inv_cell : g.inv_cell_x);
    std::uint32_t begin, end;
    kernel::fpps_segment_span(&view, c[1], c[2], c[0] >> FPPS_SEGMENT_BITS, c[0], c[0], &begin, &end);
    for (std::uint32_t j = begin; j < end; ++j) {
      if (g.original[j] == int(i)) ++seen[i];
      if (j > begin) {
        EXPECT_LT(g.original[j - 1], g.original[j]) << "stable within a cell";
      }
    }
  }
  for (std::size_t j = 0; j < t.size(); ++j) EXPECT_EQ(g.x[j], t.point(std::size_t(g.original[j])).x());
  std::size_t entries = 0, segments = 0;
  for (std::size_t slot = 0; 2 * slot < g.seg_table.size(); ++slot) {
    if (g.seg_table[2 * slot] == FPPS_NO_SEGMENT) continue;
    ++segments;
    const std::uint32_t length = (g.seg_table[2 * slot + 1] >> 24) + 1;
    EXPECT_GE(length, 1u);
    EXPECT_LE(length, std::uint32_t(FPPS_SEGMENT));
    entries += length + 1;
  }
  EXPECT_EQ(segments, g.segments);
  EXPECT_EQ(entries, g.span_start.size());
  for (int s : seen) EXPECT_EQ(s, 1);
}

TEST(Grid, HashedGridForHugeSparseBoxesIsStillExact) {
  // 3000 points over a 2 km box with r = 0.5 m: ~6.4e10 cells, far over the dense limit.
  PointCloud target = randomCloud(3000, 1000, 5);
  const TargetGrid g = buildTargetGrid(target, 0.5);
  EXPECT_NE(g.seg_mask, 0u);
  EXPECT_LT(g.bytes(), std::size_t(1) << 20);
  // Sources near targets and a motion that moves them centimetres (1e-4 rad
  // over 1 km: 10 cm), so that most keep a correspondence.
  CpuGridBackend cpu({});
  expectSameAsFlann(cpu, target, test::nearTargets(target, 500, 6, 0.3f, 6), 0.25, 400,
                    rigidMotion(0.0001, 0, 0, {0.05, 0, 0}));
  EXPECT_NE(cpu.description().find("hashed"), std::string::npos) << cpu.description();
}

TEST(Grid, TinyRadiiOverHugeBoxesStayBoundedInMemory) {
  // 1 mm over 10 km: the cell is widened to what float coordinates resolve
  // (1e-6 of the extent), the table is hashed, memory stays O(points).
  PointCloud target = randomCloud(2000, 5000, 7);
  const TargetGrid g = buildTargetGrid(target, 0.001);
  EXPECT_NE(g.seg_mask, 0u);
  EXPECT_EQ(g.split_x, 1) << "x's cells no finer than floats resolve";
  EXPECT_LT(g.bytes(), 200u * target.size());
  CpuGridBackend cpu({});
  // Within a few float steps (~0.5 mm at 5 km) of targets, barely moved.
  expectSameAsFlann(cpu, target, test::nearTargets(target, 100, 7, 3e-4f, 6), 1e-6, 90,
                    rigidMotion(0, 0, 0, {1e-4, 0, 0}));
}

TEST(Grid, NoFiniteMaxDistanceFallsBack) {
  CpuGridBackend cpu({});
  expectSameAsFlann(cpu, randomCloud(3000, 5, 9), randomCloud(300, 5, 10), 1e300, 300);
  EXPECT_NE(cpu.description().find("no finite max distance"), std::string::npos) << cpu.description();
  cpu.moments(Eigen::Matrix4f::Identity(), 0.25);  // the description tells of the latest call
  EXPECT_EQ(cpu.description().find("fallback"), std::string::npos) << cpu.description();
}

// A source handed to the backend directly (not through the ICP, which keeps
// only finite points) with a NaN in it is refused by name, not searched.
TEST(Grid, NonFiniteSourceIsRefusedByName) {
  CpuGridBackend cpu({});
  cpu.setTarget(randomCloud(500, 5, 11));
  PointCloud source = randomCloud(50, 5, 12);
  source.data()[4 * 7 + 1] = std::numeric_limits<float>::quiet_NaN();
  try {
    cpu.setSource(source);
    FAIL() << "a NaN source was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("source cloud"), std::string::npos) << e.what();
  }
}

// The cpu backend grids a new target at once when it knows the radius, and
// keeps no copy: other radii and the FLANN fallback get the target back
// from the grid, bit for bit.
TEST(Grid, ANewTargetIsGriddedAtOnceAndRecoveredForOtherSearches) {
  const PointCloud first = sampleStreetScene(8000, 4, 1), second = sampleStreetScene(8000, 5, 1),
                   source = sampleStreetScene(500, 5, 2);
  const PointCloud back = buildTargetGrid(second, 1.0).points();
  ASSERT_EQ(back.size(), second.size());
  EXPECT_EQ(std::memcmp(back.data(), second.data(), 4 * sizeof(float) * second.size()), 0);
  CpuGridBackend cpu({});
  cpu.setTarget(first);
  cpu.setSource(source);
  cpu.moments(Eigen::Matrix4f::Identity(), 1.0);  // a radius known
  for (double max_sq : {1.0, 0.25, 1e300, 1.0}) expectSameAsFlann(cpu, second, source, max_sq, 250);
}

// A plane of points `spacing` apart over `side` metres (a surface, as scans are), a little noisy.
PointCloud plane(float side, float spacing) {
  PointCloud p;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> noise(-0.01f, 0.01f);
  for (float x = 0; x < side; x += spacing)
    for (float y = 0; y < side; y += spacing) p.push_back(x, y, 0.2f * x + noise(rng));
  return p;
}

// Crowded cells get finer ones (once, up to kMaxReach), clouds that suit
// their grid keep it, whatever reach they came with (no flip-flop), and the
// answers stay FLANN's on a dense target gridded finer.
TEST(Grid, DenseTargetsGetFinerCellsAndTheSameAnswers) {
  const PointCloud dense = plane(4, 0.025f), scan_like = plane(12, 0.125f), sparse = plane(12, 0.3f);
  const TargetGrid d = buildDensityGrid(dense, 1.0);
  EXPECT_EQ(d.reach, kMaxReach) << "hundreds of points a reach-2 cell";
  EXPECT_EQ(buildDensityGrid(sparse, 1.0).reach, kDefaultReach);
  EXPECT_EQ(buildDensityGrid(sparse, 1.0, 4).reach, kDefaultReach) << "far too coarse for 4: back to 2";
  for (int reach : {2, 3})  // 16 points a reach-2 cell: either suits it
    EXPECT_EQ(buildDensityGrid(scan_like, 1.0, reach).reach, reach);
  EXPECT_EQ(densityReach(d), d.reach);

  CpuGridBackend cpu({});
  cpu.setTarget(dense);
  cpu.setSource(randomSample(dense, 3000, 1));
  cpu.moments(Eigen::Matrix4f::Identity(), 1.0);
  ASSERT_EQ(cpu.grid()->reach, kMaxReach);
  expectSameAsFlann(cpu, dense, randomSample(dense, 3000, 2), 1.0, 2500);
  expectSameAsFlann(cpu, sparse, randomSample(sparse, 1000, 2), 1.0, 800);
  EXPECT_EQ(cpu.grid()->reach, kDefaultReach) << "the next, sparse, target";
}

// Odometry's coarse and fine grids over one map take turns: a grid for one
// distance guessed from the other's density is built once, at the reach it keeps.
TEST(Grid, TheReachGuessedFromAnotherDistancesGridIsTheOneItKeeps) {
  const TargetGrid none;
  for (const PointCloud& cloud : {plane(4, 0.025f), plane(12, 0.125f), plane(12, 0.3f), plane(40, 0.1f)})
    for (double from : {1.0, 3.0, 9.0})
      for (double to : {1.0, 2.5, 4.0, 9.0}) {
        const TargetGrid other = buildDensityGrid(cloud, from);
        const int guess = reachGuess(to, none, &other);
        EXPECT_EQ(buildDensityGrid(cloud, to, guess).reach, guess)
            << cloud.size() << " points, from " << from << " m to " << to << " m";
      }
  const TargetGrid same = buildDensityGrid(plane(4, 0.025f), 1.0), coarse = buildDensityGrid(plane(4, 0.025f), 9.0);
  EXPECT_EQ(reachGuess(1.0, same, &coarse), same.reach) << "the last grid for this distance";
  EXPECT_EQ(reachGuess(1.0, none, nullptr), kDefaultReach);
}

TEST(Grid, ResultsDoNotDependOnThreadCount) {
  const PointCloud target = sampleStreetScene(20000, 3, 1), source = sampleStreetScene(2000, 3, 2);
  Moments m[3];
  int threads[3] = {1, 2, 7};
  for (int k = 0; k < 3; ++k) {
    BackendOptions o;
    o.threads = threads[k];
    CpuGridBackend cpu(o);
    cpu.setTarget(target);
    cpu.setSource(source);
    m[k] = cpu.moments(rigidMotion(0.01, 0, 0, {0.1, 0, 0}), 1.0);
  }
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(m[k].count, m[0].count);
    EXPECT_EQ(m[k].sum_target_source, m[0].sum_target_source);
    EXPECT_EQ(m[k].sum_squared_distance, m[0].sum_squared_distance);
  }
}

// The box of a cloud large enough to be split across threads: each part's
// extremes count (here the least and greatest points lie in different
// parts, away from the ends), and a NaN anywhere shows in the probe.
TEST(PointBox, LargeCloudsSplitAcrossThreadsGiveTheWholeBoxAndTheirNaN) {
  PointCloud cloud = randomCloud(120000, 10.0f, 5);
  std::vector<float> xyzw(cloud.data(), cloud.data() + 4 * cloud.size());
  const float low[3] = {-11, -12, -13}, high[3] = {14, 15, 16};
  for (int a = 0; a < 3; ++a) {
    xyzw[4 * (90000 + a) + std::size_t(a)] = low[a];   // second half
    xyzw[4 * (20000 + a) + std::size_t(a)] = high[a];  // first half
  }
  const PointBox box = pointBox(PointCloud::fromBuffer(xyzw.data(), cloud.size(), 4));
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(box.lo[a], low[a]) << a;
    EXPECT_EQ(box.hi[a], high[a]) << a;
  }
  EXPECT_EQ(box.probe, 0.0f);
  xyzw[4 * 100000 + 1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(std::isnan(pointBox(PointCloud::fromBuffer(xyzw.data(), cloud.size(), 4)).probe));
  xyzw[4 * 100000 + 1] = 0, xyzw[4 * 30000 + 2] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(pointBox(PointCloud::fromBuffer(xyzw.data(), cloud.size(), 4)).probe == 0.0f);
}

// The host's libm-free rounding and cell coordinates against libm, where
// float halves and negative values make them differ if anything does.
TEST(KernelMath, RoundingAndFloorEqualLibm) {
  std::mt19937 rng(3);
  std::vector<float> values = {0.5f,       -0.5f,       1.5f,       -2.5f, 4194303.5f, 4194304.5f, -4194304.5f,
                               8388607.5f, -8388607.5f, 8388608.0f, 1e12f, -1e12f,     0.0f,       -0.0f};
  for (int e = -4; e < 40; ++e)
    for (int k = 0; k < 200; ++k) values.push_back(std::ldexp(std::uniform_real_distribution<float>(-1, 1)(rng), e));
  for (float v : values) {
    EXPECT_EQ(kernel::fpps_round_even(v), static_cast<std::int64_t>(std::nearbyint(v))) << v;
    EXPECT_EQ(kernel::fpps_round_even_portable(v), static_cast<std::int64_t>(std::nearbyint(v))) << v;
    const float w = std::fmod(v, 3000.0f);
    EXPECT_EQ(kernel::fpps_cell_coord(w, 0.0f, 1.0f), std::max(-2, int(std::min(std::floor(double(w)), 4194304.0))))
        << w;
  }
}

}  // namespace
}  // namespace fpps
