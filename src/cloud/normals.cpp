#include "fpps/normals.h"

#include <cmath>
#include <stdexcept>

#include "backend/kernel_math.h"
#include "backend/thread_count.h"
#include "cloud/normal_grid.h"

namespace fpps {

NormalField::NormalField(const PointCloud& cloud, const NormalOptions& o, std::shared_ptr<const TargetGrid> search) {
  reset(cloud, o, std::move(search));
}

void NormalField::reset(const PointCloud& cloud, const NormalOptions& o, std::shared_ptr<const TargetGrid> search) {
  if (!(o.radius > 0) || !std::isfinite(o.radius))
    throw std::invalid_argument("fpps: normal estimation needs a finite, positive radius");
  if (o.min_neighbors < 3) throw std::invalid_argument("fpps: normal estimation needs at least 3 neighbours");
  cloud_ = &cloud;
  options_ = o;
  grid_.reset();
  normals_.nxyz.assign(4 * cloud.size(), 0.0f);  // in the memory of the last field, where reset
  normals_.valid = 0;
  known_.assign(cloud.size(), 0);
  if (cloud.empty()) return;
  const bool shared =
      search && search->givenPoints() == cloud.size() && sameGrid(*search, o.radius, kNormalGridReach);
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
  const TargetGrid& g = *grid_;
  const kernel::fpps_grid view = g.view();
  const float r2 = float(options_.radius * options_.radius);
  const int threads = threadCount(options_.threads);
  std::size_t valid = 0;
  const long n = long(todo.size());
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
