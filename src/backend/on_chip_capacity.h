#pragma once
// The HLS kernel's refusal of a target larger than its on-chip copy
// (kernels/hls/nn_accumulate_hls.h: minus the capacity in the count slot),
// read back the same way by every host that can load its xclbin: the xrt
// backend, and the opencl backend on Xilinx's OpenCL platform.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace fpps {

inline void checkOnChipCapacity(std::int64_t count_slot, std::size_t n_target) {
  if (count_slot >= 0) return;
  throw std::runtime_error("fpps: the target's " + std::to_string(n_target) +
                           " points exceed the kernel's on-chip capacity of " + std::to_string(-count_slot) +
                           " (FPPS_MAX_TARGET of the HLS wrapper): subsample the target, or rebuild the xclbin with a "
                           "larger -DFPPS_XCLBIN_MAX_TARGET or from the OpenCL C kernel, which streams from HBM");
}

}  // namespace fpps
