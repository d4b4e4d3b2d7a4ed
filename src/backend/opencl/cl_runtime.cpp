#include "cl_runtime.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include "fpps/io.h"
#include "fpps/opencl_devices.h"

namespace fpps::ocl {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

std::string typeName(cl_device_type t) {
  if (t & CL_DEVICE_TYPE_GPU) return "gpu";
  if (t & CL_DEVICE_TYPE_CPU) return "cpu";
  if (t & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  return "other";
}

std::string listing(const std::vector<Device>& devices) {
  std::string s;
  for (const auto& d : devices) s += "\n  " + d.label() + " (" + typeName(d.type) + ")";
  return s.empty() ? " none" : s;
}

}  // namespace

std::string errorName(cl_int code) {
  switch (code) {
#define FPPS_CL_ERROR(name) \
  case name:                \
    return #name;
    FPPS_CL_ERROR(CL_SUCCESS)
    FPPS_CL_ERROR(CL_DEVICE_NOT_FOUND)
    FPPS_CL_ERROR(CL_DEVICE_NOT_AVAILABLE)
    FPPS_CL_ERROR(CL_COMPILER_NOT_AVAILABLE)
    FPPS_CL_ERROR(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    FPPS_CL_ERROR(CL_OUT_OF_RESOURCES)
    FPPS_CL_ERROR(CL_OUT_OF_HOST_MEMORY)
    FPPS_CL_ERROR(CL_PROFILING_INFO_NOT_AVAILABLE)
    FPPS_CL_ERROR(CL_BUILD_PROGRAM_FAILURE)
    FPPS_CL_ERROR(CL_INVALID_VALUE)
    FPPS_CL_ERROR(CL_INVALID_DEVICE_TYPE)
    FPPS_CL_ERROR(CL_INVALID_PLATFORM)
    FPPS_CL_ERROR(CL_INVALID_DEVICE)
    FPPS_CL_ERROR(CL_INVALID_CONTEXT)
    FPPS_CL_ERROR(CL_INVALID_COMMAND_QUEUE)
    FPPS_CL_ERROR(CL_INVALID_MEM_OBJECT)
    FPPS_CL_ERROR(CL_INVALID_BINARY)
    FPPS_CL_ERROR(CL_INVALID_BUILD_OPTIONS)
    FPPS_CL_ERROR(CL_INVALID_PROGRAM)
    FPPS_CL_ERROR(CL_INVALID_PROGRAM_EXECUTABLE)
    FPPS_CL_ERROR(CL_INVALID_KERNEL_NAME)
    FPPS_CL_ERROR(CL_INVALID_KERNEL)
    FPPS_CL_ERROR(CL_INVALID_ARG_INDEX)
    FPPS_CL_ERROR(CL_INVALID_ARG_VALUE)
    FPPS_CL_ERROR(CL_INVALID_ARG_SIZE)
    FPPS_CL_ERROR(CL_INVALID_KERNEL_ARGS)
    FPPS_CL_ERROR(CL_INVALID_WORK_DIMENSION)
    FPPS_CL_ERROR(CL_INVALID_WORK_GROUP_SIZE)
    FPPS_CL_ERROR(CL_INVALID_WORK_ITEM_SIZE)
    FPPS_CL_ERROR(CL_INVALID_GLOBAL_OFFSET)
    FPPS_CL_ERROR(CL_INVALID_EVENT)
    FPPS_CL_ERROR(CL_INVALID_OPERATION)
    FPPS_CL_ERROR(CL_INVALID_BUFFER_SIZE)
    FPPS_CL_ERROR(CL_INVALID_GLOBAL_WORK_SIZE)
    FPPS_CL_ERROR(CL_PLATFORM_NOT_FOUND_KHR)
#undef FPPS_CL_ERROR
  }
  return "OpenCL error " + std::to_string(code);
}

std::vector<Device> listDevices() {
  std::vector<cl::Platform> platforms;
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error& e) {
    if (e.err() == CL_PLATFORM_NOT_FOUND_KHR) return {};  // the ICD loader found no platform
    throw Error(std::string("fpps: listing OpenCL platforms: ") + errorName(e.err()));
  }
  std::vector<Device> out;
  for (const auto& p : platforms) {
    std::vector<cl::Device> devices;
    try {
      p.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;  // a platform with no devices
    }
    for (const auto& d : devices) {
      Device x;
      x.platform = p;
      x.device = d;
      x.platform_name = p.getInfo<CL_PLATFORM_NAME>();
      x.name = d.getInfo<CL_DEVICE_NAME>();
      x.version = d.getInfo<CL_DEVICE_VERSION>();
      x.driver = d.getInfo<CL_DRIVER_VERSION>();
      x.type = d.getInfo<CL_DEVICE_TYPE>();
      x.compute_units = d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
      x.global_memory = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
      x.local_memory = d.getInfo<CL_DEVICE_LOCAL_MEM_SIZE>();
      x.max_allocation = d.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
      x.max_work_group = d.getInfo<CL_DEVICE_MAX_WORK_GROUP_SIZE>();
      out.push_back(x);
    }
  }
  return out;
}

Device selectDevice(const std::string& requested) {
  std::string wanted = requested;
  if (wanted.empty()) {
    const char* env = std::getenv("FPPS_OPENCL_DEVICE");
    if (env) wanted = env;
  }
  const std::vector<Device> devices = listDevices();
  if (devices.empty()) throw Error(std::string("fpps: no OpenCL platform or device found (") + kOpenClDriverHint + ")");
  if (wanted.empty()) {
    for (const auto& d : devices)
      if (d.type & CL_DEVICE_TYPE_GPU) return d;
    return devices.front();
  }
  const std::string w = lower(wanted);
  for (const auto& d : devices)
    if (lower(d.label()).find(w) != std::string::npos || typeName(d.type) == w) return d;
  throw Error("fpps: no OpenCL device matches '" + wanted + "'; found:" + listing(devices));
}

Session::Session(const Device& d) : device(d) {
  guarded("creating an OpenCL context on " + d.label(), [&] {
    context = cl::Context(d.device);
    queue = cl::CommandQueue(context, d.device, CL_QUEUE_PROFILING_ENABLE);
    return 0;
  });
}

namespace {
cl::Program finishBuild(const Session& s, cl::Program program, const std::string& options, const std::string& what) {
  try {
    program.build({s.device.device}, options.c_str());
  } catch (const cl::Error& e) {
    std::string log;
    try {
      log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(s.device.device);
    } catch (const cl::Error&) {
    }
    throw Error("fpps: building " + what + " for " + s.device.label() + " failed (" + errorName(e.err()) +
                "), options '" + options + "'; build log:\n" + log);
  }
  return program;
}
}  // namespace

cl::Program buildProgram(const Session& s, const std::string& source, const std::string& options) {
  cl::Program program = guarded("creating a program", [&] { return cl::Program(s.context, source); });
  return finishBuild(s, program, options, "the OpenCL kernels");
}

cl::Program loadBinaryProgram(const Session& s, const std::string& path, const std::string& options) {
  const std::string bytes = readFileBytes(path);
  const cl::Program::Binaries binaries{std::vector<unsigned char>(bytes.begin(), bytes.end())};
  std::vector<cl_int> status;
  cl::Program program = guarded("loading program binary " + path,
                                [&] { return cl::Program(s.context, {s.device.device}, binaries, &status); });
  return finishBuild(s, program, options, "binary " + path);
}

}  // namespace fpps::ocl
