// Ties for the nearest target go to the lowest target index, on every backend
// and search: equally near targets (duplicates in the target, sources halfway
// between two targets) are common at ICP's first step, and one rule keeps
// the backends' correspondences, and so their transforms, identical.
#include <gtest/gtest.h>

#include "fpps/backend.h"
#include "test_data.h"

namespace fpps {
namespace {

struct Searcher {
  std::string backend, search;
};

std::vector<Searcher> searchers() {
  std::vector<Searcher> out;
  for (const std::string& b : test::runnableBackends()) {
    if (b == "opencl") {
      out.push_back({b, "grid"});
      out.push_back({b, "brute"});
    } else {
      out.push_back({b, ""});
    }
  }
  return out;
}

void PrintTo(const Searcher& s, std::ostream* os) { *os << s.backend << (s.search.empty() ? "" : "/" + s.search); }

class Ties : public ::testing::TestWithParam<Searcher> {};

TEST_P(Ties, GoToTheLowestTargetIndex) {
  // Target: block A (1000 points), others, A again, the first 200 of A a
  // third time, then pairs of points 1 m apart in x on an exact 1/8 m
  // lattice (the farther-right one first, so the nearer-left wins only by
  // index). Coordinates are multiples of 1/8: every distance below is exact.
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
    target.push_back(c + dx);  // index halfway + 2i
    target.push_back(c - dx);  // halfway + 2i + 1: as near, higher index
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

  BackendOptions options;
  options.search = GetParam().search;
  auto backend = makeBackend(GetParam().backend, options);
  backend->setTarget(target);
  backend->setSource(source);
  backend->prepareSearch(1.0);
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

INSTANTIATE_TEST_SUITE_P(AllBackends, Ties, ::testing::ValuesIn(searchers()), [](const auto& info) {
  return info.param.backend + (info.param.search.empty() ? "" : "_" + info.param.search);
});

}  // namespace
}  // namespace fpps
