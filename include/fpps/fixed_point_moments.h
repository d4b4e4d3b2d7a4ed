#pragma once
// Exact, order-independent accumulation of the ICP moments.
//
// Every backend (host or OpenCL kernel, any work-group size, NDRange or
// FPGA-style task) computes each correspondence's contributions in float the
// same way, scales them by powers of two and rounds them to 64-bit integers.
// Integer sums do not depend on the order of summation, so the moments - and
// with them the whole ICP trajectory - are bit-identical across runs, devices'
// work-group sizes, kernel variants and backends. The scales are chosen per
// call from bounds on the values so that no sum can overflow.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "fpps/moments.h"
#include "fpps/point_cloud.h"

namespace fpps {

// The layout of the 17 sums, shared with kernels/cl/nn_accumulate.cl.
enum MomentSlot : int {
  kCount = 0,
  kSource = 1,        // 3 values: sum of (s - o)
  kTarget = 4,        // 3 values: sum of (t - o)
  kTargetSource = 7,  // 9 values, row-major: sum of (t - o)_r * (s - o)_c
  kSquaredDistance = 16,
  kMomentSlots = 17
};

struct FixedPointScales {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  float linear = 1, product = 1, squared = 1;  // powers of two

  // Bounds: |s - o|, |t - o| <= radius for every inlier, d^2 <= max_squared,
  // at most n inliers.
  static FixedPointScales choose(const Eigen::Vector3f& origin, double radius, double max_squared, std::size_t n);
};

// Bounds of the clouds a backend holds, from which each call's scales follow.
class MomentBounds {
 public:
  // Throws std::invalid_argument when the cloud spans more than float
  // coordinates can resolve (over 1e6 m from its centre).
  void setTarget(const PointCloud& target);
  // The same from the target's bounding box (finite), where it is known.
  void setTargetBox(const float lo[3], const float hi[3]);
  void setSource(const PointCloud& source);
  // The same from the source's bounding box (finite) and size.
  void setSourceBox(const float lo[3], const float hi[3], std::size_t n);
  FixedPointScales scales(const Eigen::Matrix4f& T, double max_squared_distance) const;

 private:
  Eigen::Vector3f target_centre_ = Eigen::Vector3f::Zero(), source_centre_ = Eigen::Vector3f::Zero();
  double target_radius_ = 0, source_radius_ = 0;
  std::size_t source_size_ = 0;
};

// The largest power of two p with p * bound * n <= 2^62: a scale under which n
// values of magnitude <= bound sum in an int64 without overflow.
float fixedPointScale(double bound, std::size_t n);

using FixedPointSums = std::array<std::int64_t, kMomentSlots>;

// Adds one correspondence (absolute s and t, squared distance d2).
void addFixedPoint(FixedPointSums& sums, const FixedPointScales& k, const float* s, const float* t, float d2);
Moments toMoments(const FixedPointSums& sums, const FixedPointScales& k);

}  // namespace fpps
