#pragma once
#include <string>

namespace fpps {
// What to do where no OpenCL platform or device is found (the ICD loader,
// bundled in the wheel, reads /etc/OpenCL/vendors or OCL_ICD_VENDORS).
constexpr const char* kOpenClDriverHint =
    "install an OpenCL driver, e.g. pocl-opencl-icd (Debian, Ubuntu) or a GPU vendor's, or point OCL_ICD_VENDORS at "
    "a folder of .icd files";
// A readable table of every OpenCL platform and device with its key limits
// and whether it builds and runs fpps's kernels. Never throws: problems are
// part of the text.
std::string describeOpenClDevices();
}  // namespace fpps
