#include "fpps/point_cloud.h"

#include <cmath>
#include <stdexcept>

#include "cloud/kernel_math.h"

namespace fpps {

PointCloud::PointCloud(const std::vector<Eigen::Vector3f>& points) {
  reserve(points.size());
  for (const auto& p : points) push_back(p);
}

PointCloud PointCloud::fromBuffer(const float* data, std::size_t n, std::size_t stride) {
  if (stride < 3) throw std::invalid_argument("fpps: a point buffer needs at least 3 floats per point");
  if (n > 0 && data == nullptr) throw std::invalid_argument("fpps: null point buffer");
  PointCloud cloud;
  cloud.xyzw_.resize(4 * n);
  float* out = cloud.xyzw_.data();
  for (std::size_t i = 0; i < n; ++i, out += 4, data += stride) {
    out[0] = data[0], out[1] = data[1], out[2] = data[2], out[3] = 1.0f;
  }
  return cloud;
}

void PointCloud::resize(std::size_t n) {
  const std::size_t old = size();
  xyzw_.resize(4 * n, 0.0f);
  for (std::size_t i = old; i < n; ++i) xyzw_[4 * i + 3] = 1.0f;
}

std::size_t PointCloud::countNonFinite() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < size(); ++i) n += isFinite(i) ? 0 : 1;
  return n;
}

PointCloud finitePoints(const PointCloud& cloud, std::vector<std::size_t>* kept) {
  if (cloud.countNonFinite() == 0) {  // the usual case: one block copy
    if (kept) {
      kept->resize(cloud.size());
      for (std::size_t i = 0; i < cloud.size(); ++i) (*kept)[i] = i;
    }
    return cloud;
  }
  PointCloud out;
  out.reserve(cloud.size());
  if (kept) kept->clear(), kept->reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.isFinite(i)) continue;
    out.push_back(cloud.point(i));
    if (kept) kept->push_back(i);
  }
  return out;
}

namespace {
bool isReturn(const float* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]) &&
         (p[0] != 0.0f || p[1] != 0.0f || p[2] != 0.0f);
}
}  // namespace

bool hasMissingReturns(const PointCloud& scan) {
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (!isReturn(scan.data() + 4 * i)) return true;
  return false;
}

PointCloud sensorReturns(const PointCloud& scan, std::vector<std::size_t>* kept) {
  PointCloud out;
  out.reserve(scan.size());
  if (kept) kept->clear(), kept->reserve(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (isReturn(scan.data() + 4 * i)) {
      out.push_back(scan.point(i));
      if (kept) kept->push_back(i);
    }
  return out;
}

PointCloud transformed(const PointCloud& cloud, const Eigen::Matrix4f& T) {
  const kernel::RowMajorTransform m = kernel::toRowMajor(T);
  PointCloud out;
  out.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* p = cloud.data() + 4 * i;
    if (!cloud.isFinite(i)) {
      out.push_back(p[0], p[1], p[2]);
      continue;
    }
    float q[3];
    kernel::fpps_move(m.data(), p, q);
    out.push_back(q[0], q[1], q[2]);
  }
  return out;
}

PointCloud subset(const PointCloud& cloud, const std::vector<std::size_t>& indices) {
  PointCloud out;
  out.reserve(indices.size());
  for (std::size_t i : indices) {
    if (i >= cloud.size()) throw std::out_of_range("fpps: subset index out of range");
    out.push_back(cloud.point(i));
  }
  return out;
}

}  // namespace fpps
