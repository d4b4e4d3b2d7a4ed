#pragma once
#include <string>

namespace fpps {
// A readable table of every OpenCL platform and device with its key limits
// and whether it builds and runs fpps's kernels. Never throws: problems are
// part of the text.
std::string describeOpenClDevices();
}  // namespace fpps
