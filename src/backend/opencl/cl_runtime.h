#pragma once
// The one place that talks to OpenCL: platform and device discovery and
// selection, error names, program builds (with build logs in errors) and the
// RAII objects every OpenCL-based backend uses.
#define CL_HPP_ENABLE_EXCEPTIONS
#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#include <CL/opencl.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace fpps::ocl {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string errorName(cl_int code);
// Runs f, turning cl::Error into fpps::ocl::Error("fpps: <what>: <call> failed: CL_...").
template <typename F>
auto guarded(const std::string& what, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const cl::Error& e) {
    throw Error("fpps: " + what + ": " + e.what() + " failed: " + errorName(e.err()));
  }
}

struct Device {
  cl::Platform platform;
  cl::Device device;
  std::string platform_name, name, version, driver;
  cl_device_type type = 0;
  cl_uint compute_units = 0;
  cl_ulong global_memory = 0, local_memory = 0, max_allocation = 0;
  std::size_t max_work_group = 0;
  bool is_cpu() const { return type & CL_DEVICE_TYPE_CPU; }
  std::string label() const { return platform_name + " / " + name; }
};

// Every device of every platform; empty when no platform is installed.
std::vector<Device> listDevices();
// `wanted` (or FPPS_OPENCL_DEVICE when empty) is matched case-insensitively
// against "platform / device" and the type ("gpu", "cpu", "accelerator");
// empty picks the first GPU, else the first device. Throws Error listing
// what was found when nothing matches.
Device selectDevice(const std::string& wanted);

// A context and an in-order, profiling queue on one device.
struct Session {
  explicit Session(const Device& d);
  Device device;
  cl::Context context;
  cl::CommandQueue queue;
};

// Binds a kernel's arguments in the order of its signature: each << sets
// the next one, so that order is written once, where the values are listed.
class KernelArgs {
 public:
  explicit KernelArgs(cl::Kernel& kernel) : kernel_(kernel) {}
  template <typename T>
  KernelArgs& operator<<(const T& value) {
    kernel_.setArg(next_++, value);
    return *this;
  }
  KernelArgs& absentBuffer() {  // a null __global pointer: the kernel tests for it
    kernel_.setArg(next_++, sizeof(cl_mem), nullptr);
    return *this;
  }

 private:
  cl::Kernel& kernel_;
  cl_uint next_ = 0;
};

// Builds `source` with `options`; a failure throws Error carrying the build log.
cl::Program buildProgram(const Session& s, const std::string& source, const std::string& options);
// Loads a prebuilt binary (an .xclbin for the Xilinx platform, or a cached
// device binary) and builds it.
cl::Program loadBinaryProgram(const Session& s, const std::string& path, const std::string& options);

}  // namespace fpps::ocl
