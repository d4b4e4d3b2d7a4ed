#include "fpps/normals.h"

#include <Eigen/Eigenvalues>
#include <stdexcept>
#include <thread>

#include "backend/kernel_math.h"
#include "backend/target_grid.h"

namespace fpps {

struct NormalField::Grid {
  TargetGrid grid;
};

NormalField::NormalField(const PointCloud& cloud, const NormalOptions& o) : cloud_(cloud), options_(o) {
  if (!(o.radius > 0)) throw std::invalid_argument("fpps: normal estimation needs a positive radius");
  if (o.min_neighbors < 3) throw std::invalid_argument("fpps: normal estimation needs at least 3 neighbours");
  normals_.nxyz.assign(4 * cloud.size(), 0.0f);
  known_.assign(cloud.size(), 0);
  if (!cloud.empty()) grid_ = std::make_unique<Grid>(Grid{buildTargetGrid(cloud, o.radius, 1)});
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
  const TargetGrid& g = grid_->grid;
  const kernel::fpps_grid view = g.view();
  const float r2 = float(options_.radius * options_.radius);
  const int threads = options_.threads > 0 ? options_.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  std::size_t valid = 0;
  const long n = long(todo.size());
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads) reduction(+ : valid) if (n > 256)
  for (long t = 0; t < n; ++t) {
    const std::size_t i = todo[std::size_t(t)];
    const float* p = cloud_.data() + 4 * i;
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = kernel::fpps_cell_coord(p[a], g.origin[a], g.inv_cell);
    // Moments about the query point, in double: no cancellation at KITTI ranges.
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    int count = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        for (int block = std::max(c[0] - 1, 0) >> FPPS_SEGMENT_BITS; block <= (c[0] + 1) >> FPPS_SEGMENT_BITS;
             ++block) {
          std::uint32_t begin, end;
          kernel::fpps_segment_span(&view, c[1] + dy, c[2] + dz, block, c[0] - 1, c[0] + 1, &begin, &end);
          for (std::uint32_t j = begin; j < end; ++j) {
            if (kernel::fpps_distance2(p, g.x[j], g.y[j], g.z[j]) > r2) continue;
            const Eigen::Vector3d q(double(g.x[j]) - p[0], double(g.y[j]) - p[1], double(g.z[j]) - p[2]);
            m += q;
            S.noalias() += q * q.transpose();
            ++count;
          }
        }
      }
    if (count < options_.min_neighbors) continue;
    m /= count;
    const Eigen::Matrix3d cov = S / count - m * m.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);  // closed form, as PCL's eigen33
    // Collinear or coincident (the middle eigenvalue ~0 next to the largest): no plane.
    if (!(eig.eigenvalues()(1) > 1e-6 * eig.eigenvalues()(2))) continue;
    Eigen::Vector3d normal = eig.eigenvectors().col(0);
    const Eigen::Vector3d to_view = options_.viewpoint.cast<double>() - Eigen::Vector3d(p[0], p[1], p[2]);
    if (normal.dot(to_view) < 0) normal = -normal;
    for (int a = 0; a < 3; ++a) normals_.nxyz[4 * i + std::size_t(a)] = float(normal(a));
    normals_.nxyz[4 * i + 3] = 1.0f;
    ++valid;
  }
  normals_.valid += valid;
}

Normals estimateNormals(const PointCloud& cloud, const NormalOptions& o) {
  NormalField field(cloud, o);
  std::vector<std::uint32_t> all(cloud.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint32_t(i);
  field.require(all);
  return field.normals();
}

}  // namespace fpps
