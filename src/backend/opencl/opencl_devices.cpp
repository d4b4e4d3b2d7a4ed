#include "fpps/opencl_devices.h"

#include <sstream>

#include "fpps/synthetic.h"
#include "opencl_backend.h"

namespace fpps {
namespace {
// Builds the kernels on the device and checks one small run against the
// reference, so "usable" means what it says.
std::string usability(const ocl::Device& d) {
  try {
    BackendOptions o;
    o.device = d.label();
    OpenClBackend cl(o);
    const PointCloud target = sampleStreetScene(256, 1, 1), source = sampleStreetScene(64, 1, 2);
    cl.setTarget(target);
    cl.setSource(source);
    const auto flann = makeBackend("flann");
    flann->setTarget(target);
    flann->setSource(source);
    const auto a = cl.moments(Eigen::Matrix4f::Identity(), 1.0),
               b = flann->moments(Eigen::Matrix4f::Identity(), 1.0);
    return a.count == b.count && a.sum_target_source == b.sum_target_source ? "yes"
                                                                            : "NO (results differ from the reference)";
  } catch (const std::exception& e) {
    return std::string("NO: ") + e.what();
  }
}
}  // namespace

std::string describeOpenClDevices() {
  std::ostringstream out;
  try {
    const auto devices = ocl::listDevices();
    if (devices.empty()) return std::string("opencl: no platform or device found (") + kOpenClDriverHint + ")\n";
    for (const auto& d : devices) {
      out << "opencl: " << d.label() << "\n"
          << "  type "
          << (d.is_cpu()                      ? "cpu"
              : (d.type & CL_DEVICE_TYPE_GPU) ? "gpu"
                                              : "accelerator/other")
          << ", " << d.version << ", driver " << d.driver << "\n"
          << "  compute units " << d.compute_units << ", global memory " << (d.global_memory >> 20)
          << " MiB, max allocation " << (d.max_allocation >> 20) << " MiB, local memory " << (d.local_memory >> 10)
          << " KiB, max work-group " << d.max_work_group << "\n"
          << "  runs fpps kernels: " << usability(d) << "\n";
    }
  } catch (const std::exception& e) {
    out << "opencl: " << e.what() << "\n";
  }
  return out.str();
}

}  // namespace fpps
