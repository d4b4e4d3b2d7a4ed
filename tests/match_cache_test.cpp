// The match cache (kernels/cl/fpps_match_cache.h): every answer, whether the
// cache certified it or a search renewed it, is the exact nearest target as
// brute force finds it (ties to the lowest index), along paths that take
// every branch: certified hits, renewals, points too fast for a cache, ties,
// a full cache, and points with nothing in range.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "backend/cpu_grid_backend.h"
#include "cloud/kernel_math.h"
#ifdef FPPS_HAVE_OPENCL
#include "backend/opencl/opencl_backend.h"
#endif
#include "cloud/target_grid.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

struct Nearest {
  int index = FPPS_NO_INDEX;  // original
  float d2 = INFINITY;
};

Nearest bruteNearest(const PointCloud& t, const float* s) {
  Nearest n;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const float d = kernel::fpps_distance2(s, t.data()[4 * i], t.data()[4 * i + 1], t.data()[4 * i + 2]);
    if (d < n.d2) n = {int(i), d};  // ascending i: the first of equals is the lowest
  }
  return n;
}

struct PathStats {
  int hits = 0, answers = 0;
};

// Moves each start point along a straight, decaying path (as ICP's steps
// shrink) with a little jitter, asking the cache at every step.
PathStats followPaths(const PointCloud& target, const std::vector<Eigen::Vector3f>& starts, float r, int steps,
                      float first_step, float decay, std::uint32_t seed) {
  const TargetGrid g = buildTargetGrid(target, r);
  const kernel::fpps_grid view = g.view();
  const float max_d2 = r * r;
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  PathStats stats;
  for (const Eigen::Vector3f& start : starts) {
    std::vector<float> cf(FPPS_CACHE_FLOATS, 0.0f);
    std::vector<int> ci(FPPS_CACHE_INTS, -2);
    const Eigen::Vector3f dir = Eigen::Vector3f(normal(rng), normal(rng), normal(rng)).normalized();
    Eigen::Vector3f p = start;
    float step = first_step;
    int hint = FPPS_NO_INDEX;
    for (int k = 0; k < steps; ++k) {
      const float s[3] = {p.x(), p.y(), p.z()};
      int best;
      float d2;
      stats.hits += kernel::fpps_cached_nearest(s, &view, g.reach, max_d2, hint, cf.data(), ci.data(), &best, &d2,
                                                nullptr) == FPPS_BY_CACHE;
      ++stats.answers;
      const Nearest truth = bruteNearest(target, s);
      if (truth.d2 <= max_d2) {
        EXPECT_EQ(best == FPPS_NO_INDEX ? -1 : g.original[best], truth.index) << "step " << k;
        EXPECT_EQ(d2, truth.d2) << "step " << k;
      } else {
        EXPECT_TRUE(best == FPPS_NO_INDEX || d2 > max_d2) << "step " << k;
      }
      hint = best;
      p += step * (dir + 0.2f * Eigen::Vector3f(normal(rng), normal(rng), normal(rng)));
      step *= decay;
    }
  }
  return stats;
}

std::vector<Eigen::Vector3f> startsNear(const PointCloud& target, std::size_t n, float spread, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, target.size() - 1);
  std::normal_distribution<float> normal(0.0f, spread);
  std::vector<Eigen::Vector3f> starts;
  for (std::size_t i = 0; i < n; ++i)
    starts.push_back(target.point(pick(rng)) + Eigen::Vector3f(normal(rng), normal(rng), normal(rng)));
  return starts;
}

TEST(MatchCache, ConvergingPathsGetExactAnswersMostlyFromTheCache) {
  const PointCloud target = sampleStreetScene(20000, 3, 1);
  const PathStats st = followPaths(target, startsNear(target, 60, 0.1f, 1), 1.0f, 40, 0.02f, 0.85f, 2);
  EXPECT_GT(st.hits, st.answers / 2) << "the cache should answer most converging steps";
}

TEST(MatchCache, FastPointsAreSearchedEveryTime) {
  const PointCloud target = sampleStreetScene(20000, 3, 1);
  const PathStats st = followPaths(target, startsNear(target, 30, 0.1f, 3), 1.0f, 12, 0.2f, 1.0f, 4);
  EXPECT_EQ(st.hits, 0);
}

TEST(MatchCache, SmallRadiusAndPointsWithNothingInRange) {
  const PointCloud target = sampleStreetScene(20000, 5, 1);
  PathStats st = followPaths(target, startsNear(target, 40, 0.01f, 5), 0.05f, 30, 0.001f, 0.9f, 6);
  EXPECT_GT(st.hits, 0);
  st = followPaths(target, startsNear(target, 20, 3.0f, 7), 0.5f, 20, 0.002f, 0.9f, 8);  // mostly out of range
  EXPECT_GT(st.answers, 0);
}

TEST(MatchCache, TiesOnALatticeWithDuplicatesGoToTheLowestIndex) {
  // Every point twice, on a 0.1 m lattice: equal distances everywhere, and
  // more neighbours within any radius than a cache keeps.
  PointCloud target;
  for (int pass = 0; pass < 2; ++pass)
    for (int x = 0; x < 20; ++x)
      for (int y = 0; y < 20; ++y)
        for (int z = 0; z < 3; ++z) target.push_back(0.1f * float(x), 0.1f * float(y), 0.1f * float(z));
  std::vector<Eigen::Vector3f> starts;
  for (int i = 0; i < 30; ++i)  // cell centres and lattice points: many equidistant targets
    starts.push_back(i % 2 ? Eigen::Vector3f(0.05f + 0.1f * float(i % 7), 0.05f + 0.1f * float(i % 5), 0.05f)
                           : Eigen::Vector3f(0.1f * float(i % 9), 0.1f * float(i % 4), 0.1f));
  const PathStats st = followPaths(target, starts, 0.3f, 30, 0.002f, 0.8f, 9);
  EXPECT_GT(st.hits, 0);
}

// A tie at the new position between targets the anchor saw at different
// distances: the cache must answer with the lower index, as a search does.
TEST(MatchCache, ATieTheAnchorDidNotSeeGoesToTheLowestIndex) {
  PointCloud target;
  target.push_back(0.0f, 0.0f, 0.0f);  // index 0
  target.push_back(2.0f, 0.0f, 0.0f);  // index 1, nearer to the anchor
  const TargetGrid g = buildTargetGrid(target, 10.0);
  const kernel::fpps_grid view = g.view();
  std::vector<float> cf(FPPS_CACHE_FLOATS, 0.0f);
  std::vector<int> ci(FPPS_CACHE_INTS, -2);
  int hint = FPPS_NO_INDEX, best;
  float d2;
  // A search, then a slow step that collects both about x = 1.1: each
  // says how it answered and counts the two targets it examined.
  for (const auto& [x, how] : {std::pair{1.35f, FPPS_BY_SEARCH}, std::pair{1.1f, FPPS_BY_COLLECT}}) {
    const float s[3] = {x, 0.0f, 0.0f};
    std::uint32_t scanned = 0;
    EXPECT_EQ(kernel::fpps_cached_nearest(s, &view, g.reach, 100.0f, hint, cf.data(), ci.data(), &best, &d2, &scanned),
              how);
    EXPECT_EQ(scanned, 2u);
    hint = best;
  }
  ASSERT_EQ(ci[0], 2);
  const float s[3] = {1.0f, 0.0f, 0.0f};  // equally far from both
  std::uint32_t scanned = 0;
  ASSERT_EQ(kernel::fpps_cached_nearest(s, &view, g.reach, 100.0f, hint, cf.data(), ci.data(), &best, &d2, &scanned),
            FPPS_BY_CACHE);
  EXPECT_EQ(scanned, 0u);
  EXPECT_EQ(g.original[best], 0);
  EXPECT_EQ(d2, 1.0f);
}

// The cpu backend and the OpenCL grid kernel (both structures), whose
// caches answer most of these calls, against FLANN at every step.
TEST(MatchCache, BackendsEqualFlannAlongAnIcpLikeSequence) {
  const PointCloud target = sampleStreetScene(30000, 11, 1), source = sampleStreetScene(2000, 11, 2);
  auto flann = makeBackend("flann");
  std::vector<std::unique_ptr<Backend>> backends;
  backends.push_back(std::make_unique<CpuGridBackend>(BackendOptions{}));
#ifdef FPPS_HAVE_OPENCL
  BackendOptions ndrange, task;
  ndrange.search = task.search = "grid";
  ndrange.variant = "ndrange";
  task.variant = "task";
  backends.push_back(std::make_unique<OpenClBackend>(ndrange));
  backends.push_back(std::make_unique<OpenClBackend>(task));
#endif
  flann->setTarget(target);
  flann->setSource(source);
  for (auto& b : backends) {
    b->setTarget(target);
    b->setSource(source);
  }
  for (int k = 0; k < 25; ++k) {  // steps shrinking towards a fixed pose
    const double f = std::pow(0.8, k);
    const Eigen::Matrix4f T = rigidMotion(0.03 * f, 0.005 * f, 0, {0.3 * f, -0.1 * f, 0.02 * f});
    const Correspondences ref = flann->correspondences(T, 1.0);
    const Moments mb = flann->moments(T, 1.0);
    for (auto& b : backends) {
      const Correspondences a = b->correspondences(T, 1.0);
      ASSERT_EQ(a.size(), ref.size()) << b->description() << ", step " << k;
      std::size_t differ = 0;
      for (std::size_t i = 0; i < a.size(); ++i)
        differ += a[i].source_index != ref[i].source_index || a[i].target_index != ref[i].target_index ||
                  a[i].squared_distance != ref[i].squared_distance;
      EXPECT_EQ(differ, 0u) << b->description() << ", step " << k;
      const Moments ma = b->moments(T, 1.0);
      EXPECT_EQ(ma.count, mb.count) << b->description() << ", step " << k;
      EXPECT_TRUE(ma.sum_source == mb.sum_source && ma.sum_target == mb.sum_target &&
                  ma.sum_target_source == mb.sum_target_source && ma.sum_squared_distance == mb.sum_squared_distance)
          << b->description() << ", step " << k;
    }
  }
  const std::string told = backends[0]->description();  // the cpu backend reports its caches' share
  EXPECT_NE(told.find("match caches answered"), std::string::npos) << told;
  EXPECT_EQ(told.find("answered 0 of"), std::string::npos) << told;
}

}  // namespace
}  // namespace fpps
