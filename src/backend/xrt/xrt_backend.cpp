#include "backend/xrt/xrt_backend.h"

#include <experimental/xrt_xclbin.h>
#include <xrt/xrt_bo.h>
#include <xrt/xrt_device.h>
#include <xrt/xrt_kernel.h>

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "backend/inliers.h"
#include "backend/kernel_math.h"
#include "backend/padded_target.h"
#include "backend/xrt/kernel_args.h"

namespace fpps {
namespace {

namespace arg = xrt_args;

// Buffer sizes in whole 4 KiB pages: XRT allocates page-aligned host memory
// for them, and aligned_alloc wants sizes that are multiples of the alignment.
std::size_t pages(std::size_t bytes) {
  return (std::max<std::size_t>(bytes, 1) + 4095) / 4096 * 4096;
}

struct Float4 {
  float x, y, z, w;
};

[[noreturn]] void fail(const std::string& what, const std::exception& e, const std::string& advice) {
  throw std::runtime_error("fpps: xrt: " + what + " failed: " + e.what() + (advice.empty() ? "" : " (" + advice + ")"));
}

std::string kind(bool buffer, std::size_t bytes) {
  return buffer ? "a buffer" : "a " + std::to_string(bytes) + "-byte value";
}

// The xclbin's nn_accumulate takes what this host passes, argument by
// argument (an xclbin built from another version of the kernel would read
// values as addresses); returns its compute units' names.
std::vector<std::string> checkKernel(const std::string& path) {
  const xrt::xclbin xclbin(path);
  const xrt::xclbin::kernel k = xclbin.get_kernel("nn_accumulate");
  if (!k) throw std::runtime_error("fpps: xrt: " + path + " holds no kernel nn_accumulate");
  const std::vector<xrt::xclbin::arg> args = k.get_args();
  if (args.size() != arg::count)
    throw std::runtime_error("fpps: xrt: " + path + ": nn_accumulate takes " + std::to_string(args.size()) +
                             " arguments, this host passes " + std::to_string(int(arg::count)));
  for (int i = 0; i < arg::count; ++i) {
    const xrt::xclbin::arg& a = args[std::size_t(i)];
    const bool buffer = a.get_host_type().find('*') != std::string::npos || !a.get_mems().empty();
    const arg::KernelArg& want = arg::kArgs[i];
    if (buffer != want.buffer || (!buffer && a.get_size() != want.bytes))
      throw std::runtime_error("fpps: xrt: " + path + ": nn_accumulate's argument " + std::to_string(i) + " (" +
                               a.get_name() + ") is " + kind(buffer, a.get_size()) + ", this host passes " +
                               kind(want.buffer, want.bytes) + " (" + want.name +
                               "): rebuild the xclbin from this version's kernels");
  }
  std::vector<std::string> units;
  for (const xrt::xclbin::ip& cu : k.get_cus()) {
    const std::string name = cu.get_name();  // "nn_accumulate:nn_accumulate_1"
    units.push_back(name.substr(name.find(':') + 1));
  }
  if (units.empty()) throw std::runtime_error("fpps: xrt: " + path + ": nn_accumulate has no compute unit");
  return units;
}

}  // namespace

namespace xrt_detail {
std::vector<std::pair<std::size_t, std::size_t>> splitAcross(std::size_t n, std::size_t units) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::size_t first = 0;
  for (std::size_t u = 0; u < units; ++u) {
    const std::size_t count = n / units + (u < n % units ? 1 : 0);
    out.push_back({first, count});
    first += count;
  }
  return out;
}

std::chrono::milliseconds runTimeout(double pairs) {
  if (const char* s = std::getenv("FPPS_XRT_TIMEOUT_S"); s && *s)
    return std::chrono::milliseconds(long(1000 * std::atof(s)));
  const char* emulation = std::getenv("XCL_EMULATION_MODE");
  const bool emulated = emulation && *emulation && std::string(emulation) != "noop";
  const double rate = emulated ? 1e5 : 1e8;  // pairs per second, far below a card's ~4.8e9
  return std::chrono::milliseconds(long(1000 * ((emulated ? 600.0 : 10.0) + pairs / rate)));
}

void checkPartials(const FixedPointSums& unit, std::size_t n_target) {
  if (unit[0] >= 0) return;
  throw std::runtime_error("fpps: xrt: the target's " + std::to_string(n_target) +
                           " points exceed the kernel's on-chip capacity of " + std::to_string(-unit[0]) +
                           " (FPPS_MAX_TARGET of the HLS wrapper): subsample the target, or rebuild the xclbin "
                           "with a larger FPPS_MAX_TARGET or from the OpenCL C kernel, which streams from HBM");
}
}  // namespace xrt_detail

// One compute unit: its kernel handle (bound to that unit's banks), its
// buffers, and its share of the source.
struct Unit {
  std::string name;
  xrt::kernel kernel;
  xrt::bo source, tx, ty, tz, partials, best, dist;
  std::size_t first = 0, count = 0;
};

struct XrtBackend::Device {
  xrt::device device;
  xrt::uuid uuid;
  std::vector<Unit> units;
};

XrtBackend::XrtBackend(const BackendOptions& options) : options_(options) {}
XrtBackend::~XrtBackend() = default;

std::size_t XrtBackend::computeUnits() const {
  return xrt_ ? xrt_->units.size() : 0;
}

std::string XrtBackend::description() const {
  return "xrt (" + (options_.binary.empty() ? std::string("no xclbin") : options_.binary) + ", device " +
         (options_.device.empty() ? "0" : options_.device) +
         (xrt_ ? ", " + std::to_string(xrt_->units.size()) + " compute unit" + (xrt_->units.size() > 1 ? "s" : "")
               : std::string()) +
         ")";
}

void XrtBackend::initialize() {
  if (xrt_) return;
  if (options_.binary.empty())
    throw std::invalid_argument(
        "fpps: the xrt backend needs an .xclbin: hardwareInitialize(\"fpps.xclbin\") or fpps --xclbin FILE "
        "(build one with -DFPPS_BUILD_XCLBIN=ON, see docs/alveo-u50.md)");
  if (!std::getenv("XILINX_XRT"))
    throw std::runtime_error(
        "fpps: xrt: XILINX_XRT is not set; source /opt/xilinx/xrt/setup.sh (AMD's XRT) before running");
  unsigned index = 0;
  try {
    index = options_.device.empty() ? 0u : unsigned(std::stoul(options_.device));
  } catch (const std::exception&) {
    throw std::invalid_argument("fpps: xrt: device must be an index (0, 1, ...), got '" + options_.device + "'");
  }
  std::vector<std::string> names;
  try {
    names = checkKernel(options_.binary);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind("fpps: ", 0) == 0) throw;
    fail("reading " + options_.binary, e, "is it an xclbin?");
  }
  auto d = std::make_unique<Device>();
  try {
    d->device = xrt::device(index);
  } catch (const std::exception& e) {
    fail("opening device " + std::to_string(index), e, "is an Alveo card installed? check with 'xbutil examine'");
  }
  try {
    d->uuid = d->device.load_xclbin(options_.binary);
  } catch (const std::exception& e) {
    fail("loading " + options_.binary, e, "was it built for this card's platform? 'xbutil examine' names the platform");
  }
  for (const std::string& name : names) {
    try {  // one handle per unit: XRT gives a shared handle the first unit's banks only
      Unit unit;
      unit.name = name;
      unit.kernel = xrt::kernel(d->device, d->uuid, "nn_accumulate:{" + name + "}");
      d->units.push_back(std::move(unit));
    } catch (const std::exception& e) {
      fail("opening compute unit " + name, e, "");
    }
  }
  xrt_ = std::move(d);
}

void XrtBackend::setTarget(const PointCloud& target) {
  if (target.empty()) throw std::invalid_argument("fpps: target cloud is empty");
  initialize();
  bounds_.setTarget(target);
  const auto xyz = paddedTarget(target);
  const std::size_t bytes = xyz[0].size() * sizeof(float);
  try {
    for (Unit& u : xrt_->units) {  // each unit reads its own copy, from its own banks (the link config's sp=)
      xrt::bo* bos[3] = {&u.tx, &u.ty, &u.tz};
      const int args[3] = {arg::tx, arg::ty, arg::tz};
      for (int k = 0; k < 3; ++k) {
        *bos[k] = xrt::bo(xrt_->device, pages(bytes), u.kernel.group_id(args[k]));
        bos[k]->write(xyz[std::size_t(k)].data(), bytes, 0);
        bos[k]->sync(XCL_BO_SYNC_BO_TO_DEVICE);
      }
    }
  } catch (const std::exception& e) {
    fail("uploading the target", e, "HBM bank of the xclbin's connectivity too small?");
  }
  n_target_ = target.size();
  n_blocks_ = xyz[0].size() / kTargetBlock;
}

void XrtBackend::setSource(const PointCloud& source) {
  if (source.empty()) throw std::invalid_argument("fpps: source cloud is empty");
  initialize();
  bounds_.setSource(source);
  n_source_ = source.size();
  const auto shares = xrt_detail::splitAcross(n_source_, xrt_->units.size());
  try {
    for (std::size_t i = 0; i < xrt_->units.size(); ++i) {
      Unit& u = xrt_->units[i];
      std::tie(u.first, u.count) = shares[i];
      u.source = xrt::bo(xrt_->device, pages(u.count * 16), u.kernel.group_id(arg::source));
      if (u.count) u.source.write(source.data() + 4 * u.first, u.count * 16, 0);
      u.source.sync(XCL_BO_SYNC_BO_TO_DEVICE);
      u.partials = xrt::bo(xrt_->device, pages(kMomentSlots * 8), u.kernel.group_id(arg::partials));
      u.best = xrt::bo(xrt_->device, pages(u.count * sizeof(int)), u.kernel.group_id(arg::best));
      u.dist = xrt::bo(xrt_->device, pages(u.count * sizeof(float)), u.kernel.group_id(arg::dist));
    }
  } catch (const std::exception& e) {
    fail("uploading the source", e, "");
  }
}

FixedPointSums XrtBackend::run(const Eigen::Matrix4f& T, double max_squared_distance, FixedPointScales& k) {
  if (!n_source_ || !n_target_) throw std::logic_error("fpps: xrt backend needs a source and a target");
  k = bounds_.scales(T, max_squared_distance);
  const auto row = [&](int r) { return Float4{T(r, 0), T(r, 1), T(r, 2), T(r, 3)}; };
  FixedPointSums total{};
  std::vector<xrt::run> runs;
  try {
    for (Unit& u : xrt_->units) {
      if (!u.count) continue;
      // The card fills every slot; clearing them first keeps stale values from ever looking like results.
      std::vector<std::int64_t> zero(kMomentSlots, 0);
      u.partials.write(zero.data(), zero.size() * 8, 0);
      u.partials.sync(XCL_BO_SYNC_BO_TO_DEVICE);
      xrt::run r(u.kernel);
      r.set_arg(arg::source, u.source);
      r.set_arg(arg::n_source, std::uint32_t(u.count));
      r.set_arg(arg::tx, u.tx);
      r.set_arg(arg::ty, u.ty);
      r.set_arg(arg::tz, u.tz);
      r.set_arg(arg::n_blocks, std::uint32_t(n_blocks_));
      r.set_arg(arg::row0, row(0));
      r.set_arg(arg::row1, row(1));
      r.set_arg(arg::row2, row(2));
      r.set_arg(arg::origin, Float4{k.origin.x(), k.origin.y(), k.origin.z(), 0});
      r.set_arg(arg::scales, Float4{k.linear, k.product, k.squared, floatThreshold(max_squared_distance)});
      r.set_arg(arg::partials, u.partials);
      r.set_arg(arg::best, u.best);
      r.set_arg(arg::dist, u.dist);
      r.start();  // the units run side by side
      runs.push_back(std::move(r));
    }
  } catch (const std::exception& e) {
    for (xrt::run& r : runs) r.abort();
    fail("starting nn_accumulate", e, "");
  }
  const auto timeout = xrt_detail::runTimeout(double(n_source_) / double(runs.size()) * double(16 * n_blocks_));
  std::size_t done = 0;
  try {
    for (; done < runs.size(); ++done) {
      const auto state = runs[done].wait(timeout);
      if (state != ERT_CMD_STATE_COMPLETED)
        throw std::runtime_error("kernel run ended in state " + std::to_string(int(state)) + " after at most " +
                                 std::to_string(timeout.count()) + " ms (FPPS_XRT_TIMEOUT_S sets the limit)");
    }
  } catch (const std::exception& e) {
    for (std::size_t i = done; i < runs.size(); ++i) runs[i].abort();  // leave no run on the card
    fail("running nn_accumulate", e, "");
  }
  for (Unit& u : xrt_->units) {
    if (!u.count) continue;
    FixedPointSums sums{};
    u.partials.sync(XCL_BO_SYNC_BO_FROM_DEVICE);
    u.partials.read(sums.data(), sizeof sums, 0);
    xrt_detail::checkPartials(sums, n_target_);
    for (int j = 0; j < kMomentSlots; ++j) total[std::size_t(j)] += sums[std::size_t(j)];  // integers: any order
  }
  return total;
}

Moments XrtBackend::accumulate(const Eigen::Matrix4f& T, double max_squared_distance) {
  FixedPointScales k;
  const FixedPointSums sums = run(T, max_squared_distance, k);
  return toMoments(sums, k);
}

Correspondences XrtBackend::correspondences(const Eigen::Matrix4f& T, double max_squared_distance) {
  FixedPointScales k;
  run(T, max_squared_distance, k);
  std::vector<int> index(n_source_);
  std::vector<float> dist(n_source_);
  for (Unit& u : xrt_->units) {
    if (!u.count) continue;
    u.best.sync(XCL_BO_SYNC_BO_FROM_DEVICE);
    u.dist.sync(XCL_BO_SYNC_BO_FROM_DEVICE);
    u.best.read(index.data() + u.first, u.count * sizeof(int), 0);
    u.dist.read(dist.data() + u.first, u.count * sizeof(float), 0);
  }
  return inlierCorrespondences(index, dist, n_target_, floatThreshold(max_squared_distance));
}

}  // namespace fpps
