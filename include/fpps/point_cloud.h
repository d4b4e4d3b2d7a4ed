#pragma once
// A cloud of 3D points stored as x y z w (w = 1) floats: the layout the OpenCL
// kernels read directly and FLANN reads with a 16-byte stride.
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <vector>

namespace fpps {

class PointCloud {
 public:
  PointCloud() = default;
  explicit PointCloud(const std::vector<Eigen::Vector3f>& points);

  // Copies N points from a row-major buffer of `stride` floats per point
  // (3 for x y z, 4 for KITTI's x y z reflectance); only x y z are kept.
  static PointCloud fromBuffer(const float* data, std::size_t n, std::size_t stride);

  std::size_t size() const { return xyzw_.size() / 4; }
  bool empty() const { return xyzw_.empty(); }
  void reserve(std::size_t n) { xyzw_.reserve(4 * n); }
  // n points; new ones are (0, 0, 0), to be written through data().
  void resize(std::size_t n);
  void push_back(float x, float y, float z) {
    xyzw_.push_back(x), xyzw_.push_back(y), xyzw_.push_back(z), xyzw_.push_back(1.0f);
  }
  void push_back(const Eigen::Vector3f& p) { push_back(p.x(), p.y(), p.z()); }

  Eigen::Vector3f point(std::size_t i) const { return {xyzw_[4 * i], xyzw_[4 * i + 1], xyzw_[4 * i + 2]}; }
  bool isFinite(std::size_t i) const {
    return std::isfinite(xyzw_[4 * i]) && std::isfinite(xyzw_[4 * i + 1]) && std::isfinite(xyzw_[4 * i + 2]);
  }
  // Number of points with a NaN or Inf coordinate.
  std::size_t countNonFinite() const;

  const float* data() const { return xyzw_.data(); }
  float* data() { return xyzw_.data(); }

 private:
  std::vector<float> xyzw_;
};

// The finite points of `cloud`; `kept`, if given, receives their indices in `cloud`.
PointCloud finitePoints(const PointCloud& cloud, std::vector<std::size_t>* kept = nullptr);

// A sensor's returns: organized drivers (Ouster, Livox, ROS PointCloud2 with
// is_dense false) mark a missing return with NaN or (0, 0, 0), and neither
// is a point. `kept`, if given, receives the returns' indices in `scan`.
bool hasMissingReturns(const PointCloud& scan);
PointCloud sensorReturns(const PointCloud& scan, std::vector<std::size_t>* kept = nullptr);

// Every point moved by T (computed in float, as PCL's transformPointCloud).
// Non-finite points are copied unchanged.
PointCloud transformed(const PointCloud& cloud, const Eigen::Matrix4f& T);

// The points at `indices`, in that order.
PointCloud subset(const PointCloud& cloud, const std::vector<std::size_t>& indices);

}  // namespace fpps
