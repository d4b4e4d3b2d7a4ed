// fpps's own exact k-nearest search (k-nearest normals, GICP's covariances)
// against brute force, ties included: the k least (squared distance, index),
// whatever the density, the thread count or the order of the queries.
#include "cloud/k_nearest.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "cloud/kernel_math.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

struct Row {
  std::vector<std::uint32_t> index;
  std::vector<float> d2;
};

// The k least (distance, index) of every point from point q, by brute force
// with fpps_distance2's arithmetic.
Row bruteForce(const PointCloud& c, std::uint32_t q, std::size_t k) {
  const float* s = c.data() + 4 * q;
  std::vector<std::pair<float, std::uint32_t>> all;
  for (std::uint32_t i = 0; i < c.size(); ++i) {
    const float* t = c.data() + 4 * i;
    const float dx = s[0] - t[0], dy = s[1] - t[1], dz = s[2] - t[2];
    all.push_back({dx * dx + dy * dy + dz * dz, i});
  }
  std::sort(all.begin(), all.end());
  Row r;
  for (std::size_t j = 0; j < std::min(k, all.size()); ++j)
    r.d2.push_back(all[j].first), r.index.push_back(all[j].second);
  return r;
}

void expectExact(const PointCloud& cloud, const std::vector<std::uint32_t>& queries, int k, int threads) {
  const KNearestSearch search(cloud, k);
  std::vector<std::uint32_t> index;
  std::vector<float> d2;
  search.search(queries, threads, index, d2);
  const std::size_t kk = search.k();
  ASSERT_EQ(index.size(), queries.size() * kk);
  for (std::size_t q = 0; q < queries.size(); ++q) {
    const Row ref = bruteForce(cloud, queries[q], kk);
    for (std::size_t j = 0; j < kk; ++j) {
      ASSERT_EQ(index[q * kk + j], ref.index[j]) << "query " << queries[q] << ", neighbour " << j << " of " << k;
      ASSERT_EQ(d2[q * kk + j], ref.d2[j]) << "query " << queries[q] << ", neighbour " << j;
    }
  }
}

std::vector<std::uint32_t> everyNth(std::size_t size, std::size_t step) {
  std::vector<std::uint32_t> q;
  for (std::size_t i = 0; i < size; i += step) q.push_back(std::uint32_t(i));
  return q;
}

// A street scan with stacks of repeats (equal distances: ties the index
// decides) and a unit lattice (many points at equal distances from each).
PointCloud streetWithTies() {
  const PointCloud street = sampleStreetScene(6000, 5, 1);
  std::vector<float> xyzw(street.data(), street.data() + 4 * street.size());
  for (int copy = 0; copy < 3; ++copy)
    for (std::size_t i = 0; i < 600; i += 7) xyzw.insert(xyzw.end(), xyzw.begin() + 4 * i, xyzw.begin() + 4 * i + 4);
  for (int x = 0; x < 8; ++x)
    for (int y = 0; y < 8; ++y)
      for (int z = 0; z < 3; ++z) xyzw.insert(xyzw.end(), {30.0f + x, 30.0f + y, float(z), 1.0f});
  return PointCloud::fromBuffer(xyzw.data(), xyzw.size() / 4, 4);
}

TEST(KNearest, EqualsBruteForceTiesIncluded) {
  const PointCloud cloud = streetWithTies();
  std::vector<std::uint32_t> queries = everyNth(cloud.size(), 13);
  for (std::uint32_t i = 6000; i < cloud.size(); ++i) queries.push_back(i);  // every repeat and lattice point
  for (int k : {1, 5, 10, 20, 64})
    for (int threads : {1, 2}) expectExact(cloud, queries, k, threads);
}

// A dense cluster, a sparse cloud about it and points scattered kilometres
// away: the k-th nearest of a sparse or a lone point lies a few or many
// cells off, beyond its cell's block, shell after shell.
TEST(KNearest, EqualsBruteForceWhereTheNeighboursAreFarAway) {
  std::vector<float> xyzw;
  for (const PointCloud& part :
       {test::randomCloud(3000, 2.0f, 3), test::randomCloud(400, 40.0f, 7), test::randomCloud(40, 3000.0f, 4)})
    xyzw.insert(xyzw.end(), part.data(), part.data() + 4 * part.size());
  const PointCloud cloud = PointCloud::fromBuffer(xyzw.data(), xyzw.size() / 4, 4);
  std::vector<std::uint32_t> queries = everyNth(3000, 37);
  for (std::uint32_t i = 3000; i < cloud.size(); ++i) queries.push_back(i);
  for (int k : {3, 20}) expectExact(cloud, queries, k, 2);
}

// The shared search alone (the devices' part: shells of cells grown about
// the point's own), on grids of cells far finer and far coarser than the
// points' spacing, repeats included.
TEST(KNearest, TheShellSearchEqualsBruteForceAtAnyCellSize) {
  const PointCloud random = test::randomCloud(1500, 5.0f, 8);
  std::vector<float> xyzw(random.data(), random.data() + 4 * random.size());
  for (std::size_t i = 0; i < 200; i += 3) xyzw.insert(xyzw.end(), xyzw.begin() + 4 * i, xyzw.begin() + 4 * i + 4);
  const PointCloud cloud = PointCloud::fromBuffer(xyzw.data(), xyzw.size() / 4, 4);
  for (double edge : {0.05, 0.4, 1.5, 20.0}) {
    const TargetGrid grid = buildTargetGrid(cloud, edge, 1);
    const kernel::fpps_grid view = grid.view();
    for (int k : {1, 8, 30})
      for (std::uint32_t q = 0; q < cloud.size(); q += 5) {
        std::vector<float> d2(static_cast<std::size_t>(k));
        std::vector<int> index(static_cast<std::size_t>(k));
        ASSERT_EQ(kernel::fpps_grid_knearest(cloud.data() + 4 * q, &view, k, d2.data(), index.data()), k);
        const Row ref = bruteForce(cloud, q, std::size_t(k));
        for (std::size_t j = 0; j < std::size_t(k); ++j) {
          ASSERT_EQ(std::uint32_t(index[j]), ref.index[j]) << "cells of " << edge << " m, query " << q << ", k " << k;
          ASSERT_EQ(d2[j], ref.d2[j]);
        }
      }
  }
}

TEST(KNearest, MoreNeighboursThanPointsGivesEveryPointInOrder) {
  const PointCloud cloud = test::randomCloud(7, 1.0f, 5);
  const KNearestSearch search(cloud, 20);
  EXPECT_EQ(search.k(), 7u);
  expectExact(cloud, everyNth(7, 1), 20, 1);
}

// Rows follow the queries, in any order and repeated: each the same bits.
TEST(KNearest, RowsDoNotDependOnTheQueriesOrder) {
  const PointCloud cloud = sampleStreetScene(5000, 5, 2);
  const KNearestSearch search(cloud, 10);
  std::vector<std::uint32_t> forward = everyNth(cloud.size(), 1), backward(forward.rbegin(), forward.rend());
  backward.push_back(17), backward.push_back(17);
  std::vector<std::uint32_t> a, b;
  std::vector<float> da, db;
  search.search(forward, 2, a, da);
  search.search(backward, 1, b, db);
  for (std::size_t q = 0; q < backward.size(); ++q)
    for (std::size_t j = 0; j < 10; ++j) {
      ASSERT_EQ(b[q * 10 + j], a[backward[q] * 10 + j]) << backward[q];
      ASSERT_EQ(db[q * 10 + j], da[backward[q] * 10 + j]) << backward[q];
    }
}

TEST(KNearest, RefusesWhatItCannotSearch) {
  const PointCloud cloud = test::randomCloud(50, 1.0f, 6);
  EXPECT_THROW(KNearestSearch(PointCloud(), 5), std::invalid_argument);
  EXPECT_THROW(KNearestSearch(cloud, 0), std::invalid_argument);
  std::vector<Eigen::Vector3f> bad{{0, 0, 0}, {1, 0, 0}, {std::nanf(""), 0, 0}};
  EXPECT_THROW(KNearestSearch(PointCloud(bad), 2), std::invalid_argument);
  const KNearestSearch search(cloud, 5);
  std::vector<std::uint32_t> index;
  std::vector<float> d2;
  EXPECT_THROW(search.search({3, 50}, 1, index, d2), std::out_of_range);
}

}  // namespace
}  // namespace fpps
