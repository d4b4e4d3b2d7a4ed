#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "backend/cpu_grid_backend.h"
#include "backend/flann_backend.h"
#include "fpps/backend.h"
#ifdef FPPS_HAVE_OPENCL
#include "opencl/opencl_backend.h"
#endif
#ifdef FPPS_HAVE_XRT
#include "xrt/xrt_backend.h"
#endif

namespace fpps {

const PointCloud& modelPoints(const TargetModel& model) {
  if (!model.points || model.points->empty()) throw std::invalid_argument("fpps: target cloud is empty");
  return *model.points;
}

Moments Backend::moments(const Eigen::Matrix4f& T, double max_squared_distance) {
  Pass pass;
  pass.T = T;
  pass.max_squared_distance = max_squared_distance;
  PassSums sums;
  if (!accumulate(pass, sums)) throw std::logic_error("fpps: backend " + name() + " declined a point-to-point pass");
  return sums.moments;
}

std::vector<std::string> availableBackends() {
  std::vector<std::string> names{"flann", "cpu"};
#ifdef FPPS_HAVE_OPENCL
  names.push_back("opencl");
#endif
#ifdef FPPS_HAVE_XRT
  names.push_back("xrt");
#endif
  return names;
}

std::string defaultBackendName() {
  const char* env = std::getenv("FPPS_BACKEND");
  return (env && *env) ? env : "cpu";  // the fastest exact search without a device; results equal flann's
}

const std::vector<std::string>& searchChoices() {
  static const std::vector<std::string> c = {"grid", "brute"};
  return c;
}
const std::vector<std::string>& variantChoices() {
  static const std::vector<std::string> c = {"ndrange", "task"};
  return c;
}
const std::vector<std::string>& fusedPlaneChoices() {
  static const std::vector<std::string> c = {"on", "off"};
  return c;
}

void checkChoice(const std::string& value, const std::vector<std::string>& choices, const std::string& what) {
  if (value.empty() || std::find(choices.begin(), choices.end(), value) != choices.end()) return;
  std::string list;
  for (std::size_t i = 0; i < choices.size(); ++i)
    list += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i];
  throw std::invalid_argument("fpps: unknown " + what + " '" + value + "' (" + list + "; empty: the default)");
}

void checkBackendOptions(const BackendOptions& o) {
  checkChoice(o.search, searchChoices(), "search");
  checkChoice(o.variant, variantChoices(), "OpenCL kernel variant");
  checkChoice(o.fused_plane, fusedPlaneChoices(), "fused point-to-plane setting");
}

std::unique_ptr<Backend> makeBackend(const std::string& name, const BackendOptions& options) {
  checkBackendOptions(options);
  if (name == "flann") return std::make_unique<FlannBackend>(options);
  if (name == "cpu") return std::make_unique<CpuGridBackend>(options);
#ifdef FPPS_HAVE_OPENCL
  if (name == "opencl") return std::make_unique<OpenClBackend>(options);
#endif
#ifdef FPPS_HAVE_XRT
  if (name == "xrt") return std::make_unique<XrtBackend>(options);
#elif defined(FPPS_WHEEL)
  if (name == "xrt")
    throw std::invalid_argument(
        "fpps: the portable wheel has no xrt backend (it never bundles XRT, which must match the card's driver): "
        "on the Alveo host, with its XRT installed, pip install . from fpps's source builds it");
#else
  if (name == "xrt")
    throw std::invalid_argument(
        "fpps: this build has no xrt backend (an Alveo host: AMD's XRT .deb, source /opt/xilinx/xrt/setup.sh and "
        "reconfigure; elsewhere apt-get install libxrt-dev uuid-dev; docs/alveo-u50.md)");
#endif
  std::string list;
  for (const auto& n : availableBackends()) list += (list.empty() ? "" : ", ") + n;
  throw std::invalid_argument("fpps: unknown or unavailable backend '" + name + "' (available: " + list + ")");
}

float floatThreshold(double threshold) {
  if (std::isnan(threshold)) throw std::invalid_argument("fpps: distance threshold is NaN");
  if (threshold >= double(std::numeric_limits<float>::max())) return std::numeric_limits<float>::infinity();
  float f = static_cast<float>(threshold);
  if (double(f) > threshold) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace fpps
