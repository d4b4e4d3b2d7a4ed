#pragma once
// "xrt": the FPGA-style task kernel (kernels/cl/nn_accumulate.cl built by v++
// into an .xclbin) on an Alveo card through XRT's native C++ API. The target
// goes to the card once per setTarget, the source once per setSource; per
// iteration the transform and scales are kernel arguments and 17 sums come
// back. Built when Debian's libxrt-dev (or AMD's XRT) is found.
#include <memory>

#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"

namespace fpps {

class XrtBackend : public Backend {
 public:
  explicit XrtBackend(const BackendOptions& options);
  ~XrtBackend() override;
  std::string name() const override { return "xrt"; }
  std::string description() const override;
  void initialize() override;
  void setTarget(const PointCloud& target) override;
  void setSource(const PointCloud& source) override;
  Moments accumulate(const Eigen::Matrix4f& T, double max_squared_distance) override;
  Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) override;

 private:
  struct Device;  // XRT objects, kept out of this header
  FixedPointScales run(const Eigen::Matrix4f& T, double max_squared_distance);

  BackendOptions options_;
  std::unique_ptr<Device> xrt_;
  MomentBounds bounds_;
  std::size_t n_source_ = 0, n_target_ = 0, n_blocks_ = 0;
};

}  // namespace fpps
