#include "fpps/normals.h"

#include <algorithm>
#include <cmath>
#include <flann/flann.hpp>
#include <stdexcept>

#include "cloud/kernel_math.h"
#include "cloud/normal_grid.h"
#include "cloud/thread_count.h"

namespace fpps {

struct NearestNeighbors {
  explicit NearestNeighbors(const PointCloud& cloud)
      : index(flann::Matrix<float>(const_cast<float*>(cloud.data()), cloud.size(), 3, 4 * sizeof(float)),
              flann::KDTreeSingleIndexParams(15)) {
    index.buildIndex();
  }
  flann::Index<flann::L2_Simple<float>> index;
};

namespace {

// The k nearest points of each of `indices` (rows of k), by one batched
// exact search over `threads` cores: FLANN's per-query call costs as much
// as the search itself at k = 20.
std::vector<std::size_t> nearest(const PointCloud& cloud, NearestNeighbors& knn,
                                 const std::vector<std::uint32_t>& indices, std::size_t k, int threads,
                                 std::vector<float>& dist) {
  std::vector<float> queries(3 * indices.size());
  for (std::size_t q = 0; q < indices.size(); ++q)
    for (int a = 0; a < 3; ++a) queries[3 * q + std::size_t(a)] = cloud.data()[4 * indices[q] + std::size_t(a)];
  std::vector<std::size_t> index(k * indices.size());
  dist.resize(index.size());
  flann::Matrix<std::size_t> found(index.data(), indices.size(), k);
  flann::Matrix<float> distances(dist.data(), indices.size(), k), query(queries.data(), indices.size(), 3);
  flann::SearchParams exact(flann::FLANN_CHECKS_UNLIMITED, 0.0f, false);  // knnNormal orders them
  exact.cores = threads;
  knn.index.knnSearch(query, found, distances, k, exact);
  return index;
}

// The normal of point p from its k nearest points (index, dist: k each),
// summed nearest first (ties by index): the same bits whatever order the
// tree returns them in.
void knnNormal(const PointCloud& cloud, const float* p, const std::size_t* index, const float* dist, std::size_t k,
               const NormalOptions& o, float* out) {
  std::size_t order[64];
  std::vector<std::size_t> spill(k > 64 ? k : 0);
  std::size_t* by = k > 64 ? spill.data() : order;
  for (std::size_t j = 0; j < k; ++j) by[j] = j;
  std::sort(by, by + k,
            [&](std::size_t a, std::size_t b) { return dist[a] != dist[b] ? dist[a] < dist[b] : index[a] < index[b]; });
  float sum[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, float(k)};
  for (std::size_t jj = 0; jj < k; ++jj) {
    const float* t = cloud.data() + 4 * index[by[jj]];
    const float q[3] = {t[0] - p[0], t[1] - p[1], t[2] - p[2]};
    for (int a = 0; a < 3; ++a) sum[a] += q[a];
    sum[3] += q[0] * q[0], sum[4] += q[0] * q[1], sum[5] += q[0] * q[2];
    sum[6] += q[1] * q[1], sum[7] += q[1] * q[2], sum[8] += q[2] * q[2];
  }
  kernel::fpps_normal_from_sums(sum, o.min_neighbors, p, o.viewpoint.data(), out);
}

}  // namespace

NormalField::NormalField(const PointCloud& cloud, const NormalOptions& o, std::shared_ptr<const TargetGrid> search) {
  reset(cloud, o, std::move(search));
}

void NormalField::reset(const PointCloud& cloud, const NormalOptions& o, std::shared_ptr<const TargetGrid> search) {
  if (o.neighbors == 0 && (!(o.radius > 0) || !std::isfinite(o.radius)))
    throw std::invalid_argument("fpps: normal estimation needs a finite, positive radius");
  if (o.min_neighbors < 3) throw std::invalid_argument("fpps: normal estimation needs at least 3 neighbours");
  if (o.neighbors != 0 && o.neighbors < 3)
    throw std::invalid_argument("fpps: normals from k nearest neighbours need k >= 3 (got " +
                                std::to_string(o.neighbors) + ")");
  cloud_ = &cloud;
  options_ = o;
  grid_.reset();
  knn_.reset();
  normals_.nxyz.assign(4 * cloud.size(), 0.0f);  // in the memory of the last field, where reset
  normals_.valid = 0;
  known_.assign(cloud.size(), 0);
  if (cloud.empty()) return;
  if (o.neighbors > 0) {
    knn_ = std::make_unique<NearestNeighbors>(cloud);
    return;
  }
  const bool shared = search && search->givenPoints() == cloud.size() && sameGrid(*search, o.radius, kNormalGridReach);
  grid_ = shared ? std::move(search) : std::make_shared<const TargetGrid>(buildNormalGrid(cloud, o));
}

NormalField::~NormalField() = default;

void NormalField::require(const std::vector<std::uint32_t>& indices) {
  std::vector<std::uint32_t> todo;
  for (std::uint32_t i : indices)
    if (i < known_.size() && !known_[i]) {
      known_[i] = 1;  // duplicates in `indices` are computed once
      todo.push_back(i);
    }
  if (todo.empty()) return;
  const int threads = threadCount(options_.threads);
  std::size_t valid = 0;
  const long n = long(todo.size());
  if (knn_) {
    const std::size_t k = std::min<std::size_t>(std::size_t(options_.neighbors), cloud_->size());
    std::vector<float> dist;
    const std::vector<std::size_t> index = nearest(*cloud_, *knn_, todo, k, threads, dist);
#pragma omp parallel for schedule(static) num_threads(threads) reduction(+ : valid) if (n > 256)
    for (long t = 0; t < n; ++t) {
      const std::size_t i = todo[std::size_t(t)], row = std::size_t(t) * k;
      float* out = normals_.nxyz.data() + 4 * i;
      knnNormal(*cloud_, cloud_->data() + 4 * i, index.data() + row, dist.data() + row, k, options_, out);
      valid += out[3] > 0;
    }
    normals_.valid += valid;
    return;
  }
  const TargetGrid& g = *grid_;
  const kernel::fpps_grid view = g.view();
  const float r2 = float(options_.radius * options_.radius);
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads) reduction(+ : valid) if (n > 256)
  for (long t = 0; t < n; ++t) {
    const std::size_t i = todo[std::size_t(t)];
    float* out = normals_.nxyz.data() + 4 * i;
    kernel::fpps_point_normal(cloud_->data() + 4 * i, &view, kNormalGridReach, r2, options_.min_neighbors,
                              options_.viewpoint.data(), out);
    valid += out[3] > 0;
  }
  normals_.valid += valid;
}

TargetGrid buildNormalGrid(const PointCloud& cloud, const NormalOptions& o) {
  return buildTargetGrid(cloud, o.radius, kNormalGridReach);
}

Normals estimateNormals(const PointCloud& cloud, const NormalOptions& o) {
  NormalField field(cloud, o);
  std::vector<std::uint32_t> all(cloud.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint32_t(i);
  field.require(all);
  return field.normals();
}

}  // namespace fpps
