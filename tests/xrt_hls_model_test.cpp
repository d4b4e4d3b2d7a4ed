// The xrt backend's host program driving the HLS C++ kernel
// (kernels/hls/nn_accumulate_hls.cpp, compiled here natively, with and
// without __SYNTHESIS__) through a model of the card: exactly the buffers,
// argument bytes and per-unit split the backend hands to XRT reach a real
// nn_accumulate, unit by unit, and the host sums the partials. XRT's noop
// shim executes nothing; this executes the kernel.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <optional>
#include <utility>

#include "backend/xrt/card.h"
#include "backend/xrt/xrt_backend.h"
#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "nn_accumulate_hls.h"
#include "test_data.h"

#ifdef __SYNTHESIS__
#define FPPS_MODEL_SUITE XrtThroughHlsModelOnChip  // the target copied on chip first
#else
#define FPPS_MODEL_SUITE XrtThroughHlsModel
#endif

namespace fpps {
namespace {

namespace arg = xrt_args;

// Device memory as plain bytes per (unit, argument); a launch decodes the
// value arguments by the kernel's own types and calls nn_accumulate.
class HlsModelCard : public xrt_card::Card {
 public:
  explicit HlsModelCard(std::size_t units)
      : buffers_(units), pending_(units), launches_(std::make_shared<std::size_t>(0)) {}
  // A host bug to inject: arguments a and b trade places at every launch.
  void swapAtLaunch(int a, int b) { swap_ = {a, b}; }
  void hangAtNextWait() { hang_ = true; }
  // Kernel calls so far, readable after the card is gone with its backend.
  std::shared_ptr<const std::size_t> launches() const { return launches_; }

  std::size_t units() const override { return buffers_.size(); }
  std::string describe() const override { return "the HLS kernel, run natively"; }
  void upload(std::size_t u, int a, const void* data, std::size_t bytes) override {
    if (!arg::kArgs[a].buffer) throw std::logic_error(std::string("upload to value argument ") + arg::kArgs[a].name);
    std::vector<std::uint8_t>& b = buffers_.at(u)[a];
    b.assign(bytes, 0xAB);  // fresh device memory is not zero: a kernel that relies on it shows
    if (data) std::memcpy(b.data(), data, bytes);
  }
  void download(std::size_t u, int a, void* data, std::size_t bytes) override {
    const std::vector<std::uint8_t>& b = buffers_.at(u).at(a);
    if (bytes > b.size()) throw std::logic_error("download past the end of a buffer");
    std::memcpy(data, b.data(), bytes);
  }
  void start(std::size_t u, const xrt_card::ArgumentBytes& values) override {
    for (int a = 0; a < arg::count; ++a) {
      const bool has = !values[std::size_t(a)].empty();
      if (arg::kArgs[a].buffer ? has || !buffers_.at(u).count(a) : values[std::size_t(a)].size() != arg::kArgs[a].bytes)
        throw std::logic_error(std::string("argument ") + arg::kArgs[a].name + " is not what the kernel takes");
    }
    pending_.at(u) = values;
  }
  void wait(std::chrono::milliseconds) override {
    if (std::exchange(hang_, false))
      throw std::runtime_error("fpps: xrt: nn_accumulate on the model hung and was aborted; " +
                               xrt_card::resetAdvice("0000:00:00.1"));
    for (std::size_t u = 0; u < pending_.size(); ++u)
      if (pending_[u]) launch(u, *pending_[u]), pending_[u].reset();
  }

 private:
  template <typename T>
  T value(const xrt_card::ArgumentBytes& v, int a) const {
    T out;
    std::memcpy(&out, v[std::size_t(a)].data(), sizeof out);
    return out;
  }
  template <typename T>
  T* buffer(std::size_t u, int a, std::size_t elements) {
    std::vector<std::uint8_t>& b = buffers_[u].at(a);
    if (b.size() < elements * sizeof(T))
      throw std::logic_error(std::string("the kernel would read past ") + arg::kArgs[a].name + "'s buffer");
    return reinterpret_cast<T*>(b.data());
  }
  void launch(std::size_t u, xrt_card::ArgumentBytes v) {
    const bool swap_buffers = swap_.first != swap_.second && arg::kArgs[swap_.first].buffer;
    if (swap_buffers) std::swap(buffers_[u][swap_.first], buffers_[u][swap_.second]);
    if (swap_.first != swap_.second && !swap_buffers)
      std::swap(v[std::size_t(swap_.first)], v[std::size_t(swap_.second)]);
    const auto n_source = value<std::uint32_t>(v, arg::n_source), n_blocks = value<std::uint32_t>(v, arg::n_blocks);
    const std::size_t n_target = 16 * std::size_t(n_blocks);
    nn_accumulate(buffer<float>(u, arg::source, 4 * std::size_t(n_source)), n_source,
                  buffer<float>(u, arg::tx, n_target), buffer<float>(u, arg::ty, n_target),
                  buffer<float>(u, arg::tz, n_target), n_blocks, value<fpps_float4>(v, arg::row0),
                  value<fpps_float4>(v, arg::row1), value<fpps_float4>(v, arg::row2),
                  value<fpps_float4>(v, arg::origin), value<fpps_float4>(v, arg::scales),
                  buffer<std::int64_t>(u, arg::partials, kMomentSlots), buffer<int>(u, arg::best, n_source),
                  buffer<float>(u, arg::dist, n_source));
    if (swap_buffers) std::swap(buffers_[u][swap_.first], buffers_[u][swap_.second]);
    ++*launches_;
  }

  std::vector<std::map<int, std::vector<std::uint8_t>>> buffers_;
  std::vector<std::optional<xrt_card::ArgumentBytes>> pending_;
  std::pair<int, int> swap_{0, 0};
  bool hang_ = false;
  std::shared_ptr<std::size_t> launches_;
};

struct Aligned {
  Eigen::Matrix4f T;
  int iterations;
};

template <typename Setup>
Aligned align(std::unique_ptr<Backend> backend, const PointCloud& source, const PointCloud& target, Setup setup) {
  IterativeClosestPoint icp(std::move(backend));
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setMaxIterationCount(50);
  icp.setTransformationEpsilon(1e-5);
  setup(icp);
  icp.setInputTarget(target);
  icp.setInputSource(source);
  const Eigen::Matrix4f T = icp.align();
  return {T, icp.getIterations()};
}

// The xrt backend on the model card with `units` compute units against flann,
// with `method`'s cost (point-to-plane and GICP: the card's correspondences,
// downloaded per unit, and the host's sums).
void expectBitIdenticalToFlann(const PointCloud& source, const PointCloud& target, std::size_t units,
                               const Eigen::Matrix4f& guess = Eigen::Matrix4f::Identity(),
                               Method method = Method::PointToPoint) {
  SCOPED_TRACE(std::to_string(units) + " compute unit(s), " + methodName(method));
  auto card = std::make_unique<HlsModelCard>(units);
  const auto launches = card->launches();
  const auto guessed = [&](IterativeClosestPoint& icp) {
    icp.setTransformationMatrix(guess);
    icp.setMethod(method);
  };
  const Aligned xrt = align(std::make_unique<XrtBackend>(BackendOptions{}, std::move(card)), source, target, guessed);
  const Aligned flann = align(makeBackend("flann"), source, target, guessed);
  EXPECT_EQ(xrt.iterations, flann.iterations);
  EXPECT_TRUE(xrt.T == flann.T) << "xrt (HLS model):\n" << xrt.T << "\nflann:\n" << flann.T;
  EXPECT_EQ(*launches, std::size_t(xrt.iterations) * std::min<std::size_t>(units, source.size()))
      << "one kernel call per compute unit and iteration";
}

class FPPS_MODEL_SUITE : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FPPS_MODEL_SUITE, BunnyIsBitIdenticalToFlann) {
  const std::string a = test::dataDir() + "/pcl/bun0.pcd", b = test::dataDir() + "/pcl/bun4.pcd";
  FPPS_REQUIRE_FILE(a);
  FPPS_REQUIRE_FILE(b);
  expectBitIdenticalToFlann(readCloud(b), readCloud(a), GetParam());
}

TEST_P(FPPS_MODEL_SUITE, KittiPairIsBitIdenticalToFlann) {
  FPPS_REQUIRE_FILE(test::kittiScan("07", 1));
  const PointCloud target = readCloud(test::kittiScan("07", 0));
  ASSERT_LE(target.size(), std::size_t(FPPS_MAX_TARGET));  // the on-chip copy holds it
  expectBitIdenticalToFlann(randomSample(readCloud(test::kittiScan("07", 1)), 1024, 1), target, GetParam());
}

TEST_P(FPPS_MODEL_SUITE, KittiPairPointToPlaneAndGicpAreBitIdenticalToFlann) {
  FPPS_REQUIRE_FILE(test::kittiScan("07", 1));
  const PointCloud target = readCloud(test::kittiScan("07", 0));
  const PointCloud source = randomSample(readCloud(test::kittiScan("07", 1)), 1024, 1);
  for (Method m : {Method::PointToPlane, Method::Gicp})
    expectBitIdenticalToFlann(source, target, GetParam(), Eigen::Matrix4f::Identity(), m);
}

INSTANTIATE_TEST_SUITE_P(ComputeUnits, FPPS_MODEL_SUITE, ::testing::Values(1, 2, 4));

TEST(FPPS_MODEL_SUITE, ASwappedArgumentIsCaught) {
  const PointCloud target = sampleStreetScene(3000, 3, 1), source = sampleStreetScene(400, 3, 2);
  const Aligned flann = align(makeBackend("flann"), source, target, [](IterativeClosestPoint&) {});
  for (const auto& [a, b] : {std::pair{arg::tx, arg::ty}, std::pair{arg::row0, arg::row1}}) {
    SCOPED_TRACE(std::string(arg::kArgs[a].name) + " <-> " + arg::kArgs[b].name);
    auto card = std::make_unique<HlsModelCard>(2);
    card->swapAtLaunch(a, b);
    const Aligned wrong = align(std::make_unique<XrtBackend>(BackendOptions{}, std::move(card)), source, target,
                                [](IterativeClosestPoint&) {});
    EXPECT_FALSE(wrong.T == flann.T) << "a host passing " << arg::kArgs[a].name << " as " << arg::kArgs[b].name
                                     << " went unnoticed";
  }
}

TEST(FPPS_MODEL_SUITE, AnAbortedRunLeavesTheBackendUnusableUntilReset) {
  auto card = std::make_unique<HlsModelCard>(1);
  HlsModelCard* model = card.get();
  XrtBackend backend(BackendOptions{}, std::move(card));
  backend.setTarget(sampleStreetScene(500, 1, 1));
  backend.setSource(sampleStreetScene(50, 1, 2));
  model->hangAtNextWait();
  EXPECT_THROW(backend.moments(Eigen::Matrix4f::Identity(), 1.0), std::runtime_error);
  try {
    backend.moments(Eigen::Matrix4f::Identity(), 1.0);  // the card would run again: refused
    FAIL() << "a run after an abort was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'xrt-smi reset --device 0000:00:00.1' (XRT 2025.1 and later; 'xbutil reset --device "
                        "0000:00:00.1' before)"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("once this process has exited"), std::string::npos) << what;
  }
  EXPECT_EQ(*model->launches(), 0u);
}

#ifdef __SYNTHESIS__
TEST(FPPS_MODEL_SUITE, ATargetOverTheOnChipCapacityIsRefused) {
  const PointCloud target = sampleStreetScene(FPPS_MAX_TARGET + 100, 1, 1), source = sampleStreetScene(64, 1, 2);
  XrtBackend backend(BackendOptions{}, std::make_unique<HlsModelCard>(2));
  backend.setTarget(target);
  backend.setSource(source);
  try {
    backend.moments(Eigen::Matrix4f::Identity(), 1.0);
    FAIL() << "a target over the capacity was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exceed the kernel's on-chip capacity of " + std::to_string(FPPS_MAX_TARGET)),
              std::string::npos)
        << e.what();
  }
}
#endif

}  // namespace
}  // namespace fpps
