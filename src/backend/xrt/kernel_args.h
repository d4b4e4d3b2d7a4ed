#pragma once
// nn_accumulate's arguments as the xrt backend sets them, in index order
// (kernels/cl/nn_accumulate.cl's FPPS_ARGS, kernels/hls/nn_accumulate_hls.h):
// the buffers, and the values with their sizes. The backend checks a loaded
// xclbin against this table; the tests' xclbin is written from it.
#include <cstddef>

namespace fpps::xrt_args {

struct KernelArg {
  const char* name;
  bool buffer;        // a device buffer (m_axi pointer), else a value (s_axilite)
  std::size_t bytes;  // of the value (buffers: the 8-byte address)
};

enum : int { source, n_source, tx, ty, tz, n_blocks, row0, row1, row2, origin, scales, partials, best, dist, count };

constexpr KernelArg kArgs[count] = {{"source", true, 8},     {"n_source", false, 4}, {"tx", true, 8},
                                    {"ty", true, 8},         {"tz", true, 8},        {"n_blocks", false, 4},
                                    {"r0", false, 16},       {"r1", false, 16},      {"r2", false, 16},
                                    {"origin", false, 16},   {"scales", false, 16},  {"partials", true, 8},
                                    {"best_index", true, 8}, {"best_dist", true, 8}};

}  // namespace fpps::xrt_args
