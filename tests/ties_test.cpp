// Ties for the nearest target go to the lowest target index, on every backend
// and search: equally near targets (duplicates in the target, sources halfway
// between two targets) are common at ICP's first step, and one rule keeps
// the backends' correspondences, and so their transforms, identical.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <limits>
#include <set>

#include "cloud/target_grid.h"
#include "fpps/backend.h"
#include "test_data.h"

namespace fpps {
namespace {

struct Searcher {
  std::string backend, search, variant;  // variant: opencl's kernel structure ("" = the device's default)
};

std::vector<Searcher> searchers() {
  std::vector<Searcher> out;
  for (const std::string& b : test::runnableBackends()) {
    if (b == "opencl") {
      for (const char* search : {"grid", "brute"})
        for (const char* variant : {"ndrange", "task"}) out.push_back({b, search, variant});
    } else {
      out.push_back({b, "", ""});
    }
  }
  return out;
}

void PrintTo(const Searcher& s, std::ostream* os) {
  *os << s.backend << (s.search.empty() ? "" : "/" + s.search) << (s.variant.empty() ? "" : "/" + s.variant);
}

class Ties : public ::testing::TestWithParam<Searcher> {
 protected:
  // The searcher under test, with the clouds, ready for a search within 1 m.
  std::unique_ptr<Backend> searcherFor(const PointCloud& target, const PointCloud& source) const {
    BackendOptions options;
    options.search = GetParam().search;
    options.variant = GetParam().variant;
    auto backend = makeBackend(GetParam().backend, options);
    backend->setTarget(target);
    backend->setSource(source);
    return backend;
  }
};

TEST_P(Ties, GoToTheLowestTargetIndex) {
  // Target: block A (1000 points), others, A again, the first 200 of A a
  // third time, then pairs of points 1 m apart in x on an exact 1/8 m
  // lattice, the right one first in even pairs and the left one first in odd
  // ones (a searcher that prefers either side, or the last one found, fails
  // on half of them). Coordinates are multiples of 1/8: every distance below is exact.
  const PointCloud random = test::randomCloud(4000, 5, 21);
  auto lattice = [](const Eigen::Vector3f& p) { return Eigen::Vector3f((p * 8).array().round() / 8); };
  PointCloud target;
  for (std::size_t i = 0; i < 4000; ++i) target.push_back(lattice(random.point(i)));  // A: 0..999
  for (std::size_t i = 0; i < 1000; ++i) target.push_back(target.point(i));           // 4000..4999
  for (std::size_t i = 0; i < 200; ++i) target.push_back(target.point(i));            // 5000..5199
  const std::size_t halfway = target.size();
  const Eigen::Vector3f far(20, 20, 20), dx(0.5f, 0, 0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3f c = far + Eigen::Vector3f(2.0f * float(i), 0, 0);
    const Eigen::Vector3f left = c - dx, right = c + dx, first = i % 2 ? left : right, second = i % 2 ? right : left;
    target.push_back(first);   // index halfway + 2i
    target.push_back(second);  // halfway + 2i + 1: as near, higher index
  }
  PointCloud source;
  std::vector<std::uint32_t> expected;
  for (std::uint32_t i = 0; i < 1000; ++i) {  // exactly on a duplicated point: its first copy wins
    source.push_back(target.point(i));
    std::uint32_t first = 0;  // the lattice may hold a point twice already
    while (target.point(first) != target.point(i)) ++first;
    expected.push_back(first);
  }
  for (int i = 0; i < 100; ++i) {  // halfway between a pair: the first of the pair
    source.push_back(far + Eigen::Vector3f(2.0f * float(i), 0, 0));
    expected.push_back(std::uint32_t(halfway + 2 * std::size_t(i)));
  }

  auto backend = searcherFor(target, source);
  const Correspondences c = backend->correspondences(Eigen::Matrix4f::Identity(), 1.0);
  ASSERT_EQ(c.size(), source.size());
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_EQ(c[i].source_index, i);
    EXPECT_EQ(c[i].squared_distance, i < 1000 ? 0.0f : 0.25f);
    if (c[i].target_index != expected[i] && ++wrong <= 5)
      ADD_FAILURE() << "source " << i << ": target " << c[i].target_index << ", expected " << expected[i];
  }
  EXPECT_EQ(wrong, 0u);
}

// A target with stacks of repeats: an organized cloud's (0, 0, 0) returns,
// every other point, and 600 copies of one point at the end. Coordinates are
// multiples of 1/8 (exact distances).
PointCloud stackedTarget() {
  const PointCloud random = test::randomCloud(3000, 4, 5);
  PointCloud target;
  for (std::size_t i = 0; i < 3000; ++i) {
    target.push_back(Eigen::Vector3f((random.point(i) * 8).array().round() / 8) + Eigen::Vector3f(0, 0, 2));
    target.push_back(0, 0, 0);
  }
  for (int i = 0; i < 600; ++i) target.push_back(target.point(10));
  return target;
}

// The nearest target of q by brute force, ties to the lowest index.
std::pair<std::uint32_t, float> bruteNearest(const PointCloud& target, const Eigen::Vector3f& q) {
  std::pair<std::uint32_t, float> best{0, std::numeric_limits<float>::infinity()};
  for (std::size_t t = 0; t < target.size(); ++t) {
    const Eigen::Vector3f d = target.point(t) - q;
    const float d2 = d.x() * d.x() + d.y() * d.y() + d.z() * d.z();
    if (d2 < best.second) best = {std::uint32_t(t), d2};
  }
  return best;
}

TEST_P(Ties, StacksOfRepeatsGiveTheAnswersOfTheWholeTarget) {
  const PointCloud target = stackedTarget();
  PointCloud source;
  for (int i = 0; i < 300; ++i) source.push_back(0, 0, 0);  // on the stack
  for (int i = 0; i < 200; ++i)                             // beside it
    source.push_back(0.125f * float(i % 5), 0.125f * float(i % 3), 0.25f * float(i % 4));
  for (int i = 0; i < 200; ++i) source.push_back(target.point(2 * std::size_t(i) * 7));  // on scan points
  for (int i = 0; i < 100; ++i) source.push_back(target.point(10) + Eigen::Vector3f(0.125f, 0, 0));
  auto backend = searcherFor(target, source);
  const Correspondences c = backend->correspondences(Eigen::Matrix4f::Identity(), 1.0);
  std::size_t wrong = 0, found = 0;
  for (std::size_t i = 0, k = 0; i < source.size(); ++i) {
    const auto [index, d2] = bruteNearest(target, source.point(i));
    if (d2 > 1.0f) continue;
    ++found;
    ASSERT_LT(k, c.size());
    ASSERT_EQ(c[k].source_index, i);
    if ((c[k].target_index != index || c[k].squared_distance != d2) && ++wrong <= 5)
      ADD_FAILURE() << "source " << i << ": target " << c[k].target_index << " at " << c[k].squared_distance
                    << ", expected " << index << " at " << d2;
    ++k;
  }
  EXPECT_EQ(c.size(), found);
  EXPECT_EQ(wrong, 0u);
  // Unbounded (PCL's fitness pass; the cpu backend's FLANN fallback): the same rule.
  const Correspondences all = backend->correspondences(Eigen::Matrix4f::Identity(), 1e300);
  ASSERT_EQ(all.size(), source.size());
  for (std::size_t i = 0; i < 300; ++i) EXPECT_EQ(all[i].target_index, 1u) << i;
}

// FLANN's tree holds each position once, whatever stacks of repeats the
// target has: its size, not only its answers (a tree with the repeats back
// answers the same, a tie search over the whole stack at a time).
TEST(Repeats, FlannsTreeHoldsEachPositionOnce) {
  const PointCloud target = stackedTarget();
  std::set<std::array<float, 3>> distinct;
  for (std::size_t i = 0; i < target.size(); ++i) {
    const Eigen::Vector3f p = target.point(i);
    distinct.insert({p.x(), p.y(), p.z()});
  }
  auto flann = makeBackend("flann", {});
  flann->setTarget(target);
  const std::string expected = std::to_string(distinct.size()) + " distinct of " + std::to_string(target.size());
  EXPECT_NE(flann->description().find(expected), std::string::npos) << flann->description() << ", not " << expected;
  EXPECT_LT(distinct.size(), 3002u);
}

TEST(Repeats, TheGridKeepsEachPositionOfACrowdedCellOnceAndGivesTheTargetBack) {
  const PointCloud target = stackedTarget();
  const TargetGrid g = buildDensityGrid(target, 1.0);
  EXPECT_EQ(g.repeats.size(), 2999u + 600u);  // the zeros but index 1, the copies of point 10
  EXPECT_EQ(g.givenPoints(), target.size());
  EXPECT_LE(g.most_in_cell, kRepeatCheck);
  EXPECT_FALSE(sameGrid(g, 1.0, g.reach));  // normals do not read a grid without its repeats
  const PointCloud back = g.points();
  ASSERT_EQ(back.size(), target.size());
  EXPECT_EQ(std::memcmp(back.data(), target.data(), 4 * sizeof(float) * target.size()), 0);
  // Repeats in cells that are not crowded stay: they cost little.
  PointCloud few = test::randomCloud(2000, 20, 3);
  for (int i = 0; i < 5; ++i) few.push_back(few.point(0));
  EXPECT_TRUE(buildDensityGrid(few, 1.0).repeats.empty());
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Ties, ::testing::ValuesIn(searchers()), [](const auto& info) {
  return info.param.backend + (info.param.search.empty() ? "" : "_" + info.param.search) +
         (info.param.variant.empty() ? "" : "_" + info.param.variant);
});

}  // namespace
}  // namespace fpps
