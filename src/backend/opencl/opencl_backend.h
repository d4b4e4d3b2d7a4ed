#pragma once
#include <memory>

#include "cl_runtime.h"
#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"

namespace fpps {

// The fused transform -> brute-force nearest neighbour -> accumulate kernel
// (kernels/cl/nn_accumulate.cl) on any OpenCL device. The clouds go to the
// device once per setTarget/setSource; per iteration only the transform and
// the scales go down (as kernel arguments) and the partial sums come back.
class OpenClBackend : public Backend {
 public:
  explicit OpenClBackend(const BackendOptions& options);
  std::string name() const override { return "opencl"; }
  std::string description() const override;
  void initialize() override;
  void setTarget(const PointCloud& target) override;
  void setSource(const PointCloud& source) override;
  Moments accumulate(const Eigen::Matrix4f& T, double max_squared_distance) override;
  Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) override;

  // Of the last accumulate/correspondences call: device time of the kernel
  // (profiling events) and wall time from argument setting to read-back.
  double lastKernelMs() const { return kernel_ms_; }
  double lastCallMs() const { return call_ms_; }
  std::size_t workGroupSize() const { return work_group_; }
  std::size_t rowsPerItem() const { return rows_; }
  bool taskVariant() const { return task_; }

 private:
  FixedPointScales run(const Eigen::Matrix4f& T, double max_squared_distance);
  cl::Buffer upload(const void* data, std::size_t bytes, const char* what);

  BackendOptions options_;
  std::unique_ptr<ocl::Session> session_;
  cl::Program program_;
  cl::Kernel kernel_;
  bool task_ = false;
  std::size_t rows_ = 0, work_group_ = 0, items_ = 0;
  MomentBounds bounds_;
  std::size_t n_source_ = 0, n_target_ = 0, n_blocks_ = 0;
  cl::Buffer source_, tx_, ty_, tz_, partials_, best_index_, best_dist_;
  std::vector<cl_long> partials_host_;
  double kernel_ms_ = 0, call_ms_ = 0;
};

}  // namespace fpps
