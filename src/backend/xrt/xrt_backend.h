#pragma once
// "xrt": the FPGA-style task kernel (kernels/cl/nn_accumulate.cl, or the HLS
// C++ wrapper, built by v++ into an .xclbin) on an Alveo card through XRT's
// native C++ API. Every compute unit of the xclbin gets the target (in its
// own banks) once per setTarget and its share of the source once per
// setSource; per iteration the transform and scales are kernel arguments,
// the units run side by side and their 17 integer sums add up (so the result
// does not depend on how many there are). Built when Debian's libxrt-dev (or
// AMD's XRT) is found. This file is the host program; the card's side (XRT)
// is behind xrt_card::Card, which tests replace by the HLS kernel run natively.
#include <chrono>
#include <memory>
#include <utility>
#include <vector>

#include "backend/xrt/card.h"
#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"

namespace fpps {

class XrtBackend : public Backend {
 public:
  explicit XrtBackend(const BackendOptions& options);
  // On a given card (tests: the HLS kernel run natively) instead of XRT's.
  XrtBackend(const BackendOptions& options, std::unique_ptr<xrt_card::Card> card);
  ~XrtBackend() override;
  std::string name() const override { return "xrt"; }
  std::string description() const override;
  void initialize() override;
  void setTarget(const TargetModel& target) override;
  void setSource(const PointCloud& source) override;
  bool accumulate(const Pass& pass, PassSums& sums) override;  // point-to-point only
  Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) override;
  std::size_t computeUnits() const;

 private:
  FixedPointSums run(const Eigen::Matrix4f& T, double max_squared_distance, FixedPointScales& k);
  xrt_card::ArgumentBytes values(const Eigen::Matrix4f& T, const FixedPointScales& k, double max_squared_distance,
                                 std::size_t unit) const;

  BackendOptions options_;
  std::unique_ptr<xrt_card::Card> card_;
  std::string unusable_;  // why the card must be reset first (an aborted run), else empty
  MomentBounds bounds_;
  std::vector<std::pair<std::size_t, std::size_t>> shares_;  // each unit's {first, count} of the source
  std::size_t n_source_ = 0, n_target_ = 0, n_blocks_ = 0;
};

namespace xrt_detail {
// Contiguous shares of n source points for `units` compute units: {first,
// count} each, counts differing by at most one (units past n get none).
std::vector<std::pair<std::size_t, std::size_t>> splitAcross(std::size_t n, std::size_t units);
// How long a run may take before it is aborted: generous on a card (room
// for a stream far slower than 16 PEs at 300 MHz), far longer under emulation
// (XCL_EMULATION_MODE); FPPS_XRT_TIMEOUT_S overrides.
std::chrono::milliseconds runTimeout(double pairs);
}  // namespace xrt_detail

}  // namespace fpps
