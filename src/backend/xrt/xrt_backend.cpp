#include "backend/xrt/xrt_backend.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "backend/inliers.h"
#include "backend/on_chip_capacity.h"
#include "backend/padded_target.h"
#include "backend/xrt/kernel_args.h"
#include "cloud/kernel_math.h"

namespace fpps {
namespace {

namespace arg = xrt_args;

template <typename T>
void put(xrt_card::ArgumentBytes& values, int index, const T& value) {
  static_assert(std::is_trivially_copyable_v<T>);
  if (sizeof(T) != arg::kArgs[index].bytes || arg::kArgs[index].buffer)
    throw std::logic_error(std::string("fpps: xrt: argument ") + arg::kArgs[index].name + " has the wrong size");
  values[std::size_t(index)].resize(sizeof(T));
  std::memcpy(values[std::size_t(index)].data(), &value, sizeof(T));
}

struct Float4 {
  float x, y, z, w;
};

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

}  // namespace xrt_detail

XrtBackend::XrtBackend(const BackendOptions& options) : options_(options) {}
XrtBackend::XrtBackend(const BackendOptions& options, std::unique_ptr<xrt_card::Card> card)
    : options_(options), card_(std::move(card)) {}
XrtBackend::~XrtBackend() = default;

std::size_t XrtBackend::computeUnits() const {
  return card_ ? card_->units() : 0;
}

std::string XrtBackend::description() const {
  const std::string binary = card_ ? card_->describe() : options_.binary.empty() ? "no xclbin" : options_.binary;
  return "xrt (" + binary + ", device " + (options_.device.empty() ? "0" : options_.device) +
         (card_ ? ", " + std::to_string(card_->units()) + " compute unit" + (card_->units() > 1 ? "s" : "")
                : std::string()) +
         ")";
}

void XrtBackend::initialize() {
  if (card_) return;
  if (options_.binary.empty())
    throw std::invalid_argument(
        "fpps: the xrt backend needs an .xclbin: hardwareInitialize(\"fpps.xclbin\") or fpps --xclbin FILE "
        "(build one with -DFPPS_BUILD_XCLBIN=ON, see docs/alveo-u50.md)");
  if (!std::ifstream(options_.binary, std::ios::binary))  // named before the environment: the user's own mistake
    throw std::runtime_error("fpps: xrt: cannot read the xclbin '" + options_.binary + "': " + std::strerror(errno));
  if (!std::getenv("XILINX_XRT"))
    throw std::runtime_error(
        "fpps: xrt: XILINX_XRT is not set; source /opt/xilinx/xrt/setup.sh (AMD's XRT) before running");
  card_ = xrt_card::openXrtCard(options_);
}

void XrtBackend::setTarget(const TargetModel& model) {
  const PointCloud& target = modelPoints(model);
  initialize();
  bounds_.setTarget(target);
  const auto xyz = paddedTarget(target);
  const std::size_t bytes = xyz[0].size() * sizeof(float);
  const int args[3] = {arg::tx, arg::ty, arg::tz};
  for (std::size_t u = 0; u < card_->units(); ++u)  // each unit reads its own copy, from its own banks
    for (int k = 0; k < 3; ++k) card_->upload(u, args[k], xyz[std::size_t(k)].data(), bytes);
  n_target_ = target.size();
  n_blocks_ = xyz[0].size() / kTargetBlock;
}

void XrtBackend::setSource(const PointCloud& source) {
  if (source.empty()) throw std::invalid_argument("fpps: source cloud is empty");
  initialize();
  bounds_.setSource(source);
  n_source_ = source.size();
  shares_ = xrt_detail::splitAcross(n_source_, card_->units());
  for (std::size_t u = 0; u < card_->units(); ++u) {
    const auto [first, count] = shares_[u];
    card_->upload(u, arg::source, count ? source.data() + 4 * first : nullptr, count * 16);
    card_->upload(u, arg::partials, nullptr, kMomentSlots * 8);
    card_->upload(u, arg::best, nullptr, count * sizeof(int));
    card_->upload(u, arg::dist, nullptr, count * sizeof(float));
  }
}

xrt_card::ArgumentBytes XrtBackend::values(const Eigen::Matrix4f& T, const FixedPointScales& k,
                                           double max_squared_distance, std::size_t unit) const {
  const auto row = [&](int r) { return Float4{T(r, 0), T(r, 1), T(r, 2), T(r, 3)}; };
  xrt_card::ArgumentBytes v;
  put(v, arg::n_source, std::uint32_t(shares_[unit].second));
  put(v, arg::n_blocks, std::uint32_t(n_blocks_));
  put(v, arg::row0, row(0));
  put(v, arg::row1, row(1));
  put(v, arg::row2, row(2));
  put(v, arg::origin, Float4{k.origin.x(), k.origin.y(), k.origin.z(), 0});
  put(v, arg::scales, Float4{k.linear, k.product, k.squared, floatThreshold(max_squared_distance)});
  return v;
}

FixedPointSums XrtBackend::run(const Eigen::Matrix4f& T, double max_squared_distance, FixedPointScales& k) {
  if (!unusable_.empty()) throw std::runtime_error(unusable_);
  if (!n_source_ || !n_target_) throw std::logic_error("fpps: xrt backend needs a source and a target");
  k = bounds_.scales(T, max_squared_distance);
  const std::vector<std::int64_t> zero(kMomentSlots, 0);
  std::size_t started = 0;
  try {
    for (std::size_t u = 0; u < card_->units(); ++u) {
      if (!shares_[u].second) continue;
      // The card fills every slot; clearing them first keeps stale values from ever looking like results.
      card_->upload(u, arg::partials, zero.data(), zero.size() * 8);
      card_->start(u, values(T, k, max_squared_distance, u));
      ++started;
    }
    card_->wait(xrt_detail::runTimeout(double(n_source_) / double(started) * double(16 * n_blocks_)));
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(xrt_card::kResetAdviceStart) != std::string::npos)
      unusable_ = e.what();  // until reset
    throw;
  }
  FixedPointSums total{};
  for (std::size_t u = 0; u < card_->units(); ++u) {
    if (!shares_[u].second) continue;
    FixedPointSums sums{};
    card_->download(u, arg::partials, sums.data(), sizeof sums);
    checkOnChipCapacity(sums[0], n_target_);
    for (int j = 0; j < kMomentSlots; ++j) total[std::size_t(j)] += sums[std::size_t(j)];  // integers: any order
  }
  return total;
}

bool XrtBackend::accumulate(const Pass& pass, PassSums& sums) {
  if (pass.cost != FusedCost::Moments) return false;
  FixedPointScales k;
  const FixedPointSums fixed = run(pass.T, pass.max_squared_distance, k);
  sums.moments = toMoments(fixed, k);
  return true;
}

Correspondences XrtBackend::correspondences(const Eigen::Matrix4f& T, double max_squared_distance) {
  FixedPointScales k;
  run(T, max_squared_distance, k);
  std::vector<int> index(n_source_);
  std::vector<float> dist(n_source_);
  for (std::size_t u = 0; u < card_->units(); ++u) {
    const auto [first, count] = shares_[u];
    if (!count) continue;
    card_->download(u, arg::best, index.data() + first, count * sizeof(int));
    card_->download(u, arg::dist, dist.data() + first, count * sizeof(float));
  }
  return inlierCorrespondences(index, dist, n_target_, floatThreshold(max_squared_distance));
}

}  // namespace fpps
