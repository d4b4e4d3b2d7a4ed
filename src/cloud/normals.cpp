#include "fpps/normals.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cloud/k_nearest.h"
#include "cloud/kernel_math.h"
#include "cloud/normal_grid.h"
#include "cloud/thread_count.h"

namespace fpps {

struct NearestNeighbors {
  KNearestSearch search;
};

namespace {

// The normal of point p from its k nearest points (rows of k, nearest first,
// ties by index, as the search gives them): the same bits whatever searched.
void knnNormal(const PointCloud& cloud, const float* p, const std::uint32_t* index, std::size_t k,
               const NormalOptions& o, float* out) {
  float sum[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, float(k)};
  for (std::size_t j = 0; j < k; ++j) {
    const float* t = cloud.data() + 4 * index[j];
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
    knn_ = std::make_unique<NearestNeighbors>(NearestNeighbors{KNearestSearch(cloud, o.neighbors)});
    return;
  }
  const bool shared = search && gridServesNormals(*search, cloud, o);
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
    const std::size_t k = knn_->search.k();
    std::vector<std::uint32_t> index;
    std::vector<float> dist;
    knn_->search.search(todo, threads, index, dist);
#pragma omp parallel for schedule(static) num_threads(threads) reduction(+ : valid) if (n > 64)
    for (long t = 0; t < n; ++t) {
      const std::size_t i = todo[std::size_t(t)], row = std::size_t(t) * k;
      float* out = normals_.nxyz.data() + 4 * i;
      knnNormal(*cloud_, cloud_->data() + 4 * i, index.data() + row, k, options_, out);
      valid += out[3] > 0;
    }
    normals_.valid += valid;
    return;
  }
  const TargetGrid& g = *grid_;
  const kernel::fpps_grid view = g.view();
  const float r2 = float(options_.radius * options_.radius);
#pragma omp parallel for schedule(dynamic, 8) num_threads(threads) reduction(+ : valid) if (n > 16)
  for (long t = 0; t < n; ++t) {
    const std::size_t i = todo[std::size_t(t)];
    float* out = normals_.nxyz.data() + 4 * i;
    kernel::fpps_point_normal(cloud_->data() + 4 * i, &view, kNormalGridReach, r2, options_.min_neighbors,
                              options_.viewpoint.data(), out);
    valid += out[3] > 0;
  }
  normals_.valid += valid;
}

bool gridServesNormals(const TargetGrid& grid, const PointCloud& cloud, const NormalOptions& o) {
  return o.neighbors == 0 && grid.givenPoints() == cloud.size() && sameGrid(grid, o.radius, kNormalGridReach);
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
