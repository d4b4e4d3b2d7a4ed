#include "backend/xrt/xrt_backend.h"

#include <xrt/xrt_bo.h>
#include <xrt/xrt_device.h>
#include <xrt/xrt_kernel.h>

#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "backend/inliers.h"
#include "backend/kernel_math.h"
#include "backend/padded_target.h"

namespace fpps {
namespace {

// The kernel's argument indices (kernels/cl/nn_accumulate.cl, FPPS_ARGS).
namespace arg {
enum : int { source, n_source, tx, ty, tz, n_blocks, row0, row1, row2, origin, scales, partials, best, dist };
}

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

}  // namespace

struct XrtBackend::Device {
  xrt::device device;
  xrt::uuid uuid;
  xrt::kernel kernel;
  xrt::bo source, tx, ty, tz, partials, best, dist;
};

XrtBackend::XrtBackend(const BackendOptions& options) : options_(options) {}
XrtBackend::~XrtBackend() = default;

std::string XrtBackend::description() const {
  return "xrt (" + (options_.binary.empty() ? std::string("no xclbin") : options_.binary) + ", device " +
         (options_.device.empty() ? "0" : options_.device) + ")";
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
  try {
    d->kernel = xrt::kernel(d->device, d->uuid, "nn_accumulate");
  } catch (const std::exception& e) {
    fail("finding kernel nn_accumulate in " + options_.binary, e, "the xclbin must hold fpps's nn_accumulate");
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
    xrt::bo* bos[3] = {&xrt_->tx, &xrt_->ty, &xrt_->tz};
    const int args[3] = {arg::tx, arg::ty, arg::tz};
    for (int k = 0; k < 3; ++k) {  // each argument in its own memory bank (the link config's sp=)
      *bos[k] = xrt::bo(xrt_->device, pages(bytes), xrt_->kernel.group_id(args[k]));
      bos[k]->write(xyz[std::size_t(k)].data(), bytes, 0);
      bos[k]->sync(XCL_BO_SYNC_BO_TO_DEVICE);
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
  try {
    xrt_->source = xrt::bo(xrt_->device, pages(n_source_ * 16), xrt_->kernel.group_id(arg::source));
    xrt_->source.write(source.data(), n_source_ * 16, 0);
    xrt_->source.sync(XCL_BO_SYNC_BO_TO_DEVICE);
    xrt_->partials = xrt::bo(xrt_->device, pages(kMomentSlots * 8), xrt_->kernel.group_id(arg::partials));
    xrt_->best = xrt::bo(xrt_->device, pages(n_source_ * sizeof(int)), xrt_->kernel.group_id(arg::best));
    xrt_->dist = xrt::bo(xrt_->device, pages(n_source_ * sizeof(float)), xrt_->kernel.group_id(arg::dist));
  } catch (const std::exception& e) {
    fail("uploading the source", e, "");
  }
}

FixedPointScales XrtBackend::run(const Eigen::Matrix4f& T, double max_squared_distance) {
  if (!n_source_ || !n_target_) throw std::logic_error("fpps: xrt backend needs a source and a target");
  const FixedPointScales k = bounds_.scales(T, max_squared_distance);
  const auto row = [&](int r) { return Float4{T(r, 0), T(r, 1), T(r, 2), T(r, 3)}; };
  try {
    // The card fills every slot; clearing them first keeps stale values from ever looking like results.
    std::vector<std::int64_t> zero(kMomentSlots, 0);
    xrt_->partials.write(zero.data(), zero.size() * 8, 0);
    xrt_->partials.sync(XCL_BO_SYNC_BO_TO_DEVICE);
    xrt::run r(xrt_->kernel);
    r.set_arg(arg::source, xrt_->source);
    r.set_arg(arg::n_source, std::uint32_t(n_source_));
    r.set_arg(arg::tx, xrt_->tx);
    r.set_arg(arg::ty, xrt_->ty);
    r.set_arg(arg::tz, xrt_->tz);
    r.set_arg(arg::n_blocks, std::uint32_t(n_blocks_));
    r.set_arg(arg::row0, row(0));
    r.set_arg(arg::row1, row(1));
    r.set_arg(arg::row2, row(2));
    r.set_arg(arg::origin, Float4{k.origin.x(), k.origin.y(), k.origin.z(), 0});
    r.set_arg(arg::scales, Float4{k.linear, k.product, k.squared, floatThreshold(max_squared_distance)});
    r.set_arg(arg::partials, xrt_->partials);
    r.set_arg(arg::best, xrt_->best);
    r.set_arg(arg::dist, xrt_->dist);
    r.start();
    const auto state = r.wait(std::chrono::milliseconds(60000));
    if (state != ERT_CMD_STATE_COMPLETED)
      throw std::runtime_error("kernel run ended in state " + std::to_string(int(state)));
    xrt_->partials.sync(XCL_BO_SYNC_BO_FROM_DEVICE);
  } catch (const std::exception& e) {
    fail("running nn_accumulate", e, "");
  }
  return k;
}

Moments XrtBackend::accumulate(const Eigen::Matrix4f& T, double max_squared_distance) {
  const FixedPointScales k = run(T, max_squared_distance);
  FixedPointSums sums{};
  xrt_->partials.read(sums.data(), sizeof sums, 0);
  return toMoments(sums, k);
}

Correspondences XrtBackend::correspondences(const Eigen::Matrix4f& T, double max_squared_distance) {
  run(T, max_squared_distance);
  std::vector<int> index(n_source_);
  std::vector<float> dist(n_source_);
  xrt_->best.sync(XCL_BO_SYNC_BO_FROM_DEVICE);
  xrt_->dist.sync(XCL_BO_SYNC_BO_FROM_DEVICE);
  xrt_->best.read(index.data(), n_source_ * sizeof(int), 0);
  xrt_->dist.read(dist.data(), n_source_ * sizeof(float), 0);
  return inlierCorrespondences(index, dist, n_target_, floatThreshold(max_squared_distance));
}

}  // namespace fpps
