// The HLS C++ top function (kernels/hls/nn_accumulate_hls.cpp), compiled here
// as plain C++, gives the reference's sums and per-point matches bit for bit.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <type_traits>

#include "backend/padded_target.h"
#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"
#include "fpps/synthetic.h"
#include "nn_accumulate_hls.h"

// One suite name per build, so that ctest tells the two executables apart.
#ifdef __SYNTHESIS__
#define FPPS_HLS_SUITE HlsSynthesis
#else
#define FPPS_HLS_SUITE HlsWrapper
#endif

namespace fpps {
namespace {

struct Call {
  FixedPointSums sums{};
  std::vector<int> best;
  std::vector<float> dist;
};

// Calls the wrapper as the xrt backend drives the card: the padded target,
// and the transform, origin and scales as 16-byte values.
Call callWrapper(const PointCloud& source, const PointCloud& target, const Eigen::Matrix4f& T,
                 const FixedPointScales& k) {
  const auto xyz = paddedTarget(target);
  fpps_float4 rows[3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) rows[r].s[c] = T(r, c);
  const fpps_float4 origin{{k.origin.x(), k.origin.y(), k.origin.z(), 0}};
  const fpps_float4 scales{{k.linear, k.product, k.squared, floatThreshold(1.0)}};
  Call c;
  c.best.resize(source.size());
  c.dist.resize(source.size());
  nn_accumulate(source.data(), unsigned(source.size()), xyz[0].data(), xyz[1].data(), xyz[2].data(),
                unsigned(xyz[0].size() / kTargetBlock), rows[0], rows[1], rows[2], origin, scales, c.sums.data(),
                c.best.data(), c.dist.data());
  return c;
}

// Under -D__SYNTHESIS__ (hls_synthesis_test) the target is copied on chip
// first, into FPPS_MAX_TARGET points: the test's target must fit.
constexpr std::size_t kTargetPoints = FPPS_MAX_TARGET < 3000 ? FPPS_MAX_TARGET - 8 : 3000;

TEST(FPPS_HLS_SUITE, MatchesTheReferenceBitForBit) {
  const PointCloud target = sampleStreetScene(kTargetPoints, 5, 1), source = sampleStreetScene(333, 5, 2);
  const Eigen::Matrix4f T = rigidMotion(0.02, 0.01, 0, {0.2, -0.1, 0.05});
  MomentBounds bounds;
  bounds.setTarget(target);
  bounds.setSource(source);
  const FixedPointScales k = bounds.scales(T, 1.0);
  const Call c = callWrapper(source, target, T, k);
  const Moments hls = toMoments(c.sums, k);
  auto flann = makeBackend("flann");
  flann->setTarget(target);
  flann->setSource(source);
  const Moments ref = flann->moments(T, 1.0);
  EXPECT_GT(ref.count, 10u);
  EXPECT_EQ(hls.count, ref.count);
  EXPECT_EQ(hls.sum_source, ref.sum_source);
  EXPECT_EQ(hls.sum_target, ref.sum_target);
  EXPECT_EQ(hls.sum_target_source, ref.sum_target_source);
  EXPECT_EQ(hls.sum_squared_distance, ref.sum_squared_distance);
  // Per point, what the xrt backend reads back for correspondences(): the
  // nearest target (any distance; ties to the lowest index) and its d^2.
  const Correspondences all = flann->correspondences(T, std::numeric_limits<double>::infinity());
  ASSERT_EQ(all.size(), source.size());
  for (std::size_t i = 0; i < source.size(); ++i) {
    ASSERT_EQ(c.best[i], int(all[i].target_index)) << "source " << i;
    ASSERT_EQ(c.dist[i], all[i].squared_distance) << "source " << i;
  }
}

#ifdef __SYNTHESIS__
// The on-chip copy holds FPPS_MAX_TARGET points: a larger target is refused
// with the capacity in the count slot, never searched in part (a point
// matching target 150 of 160 came back as index 63 when it was).
TEST(FPPS_HLS_SUITE, RefusesATargetBeyondItsOnChipCapacity) {
  PointCloud target;
  for (int i = 0; i < 160; ++i) target.push_back(float(i), 0, 0);
  const PointCloud source({{150.2f, 0, 0}});
  MomentBounds bounds;
  bounds.setTarget(target);
  bounds.setSource(source);
  const Call c =
      callWrapper(source, target, Eigen::Matrix4f::Identity(), bounds.scales(Eigen::Matrix4f::Identity(), 1.0));
  EXPECT_EQ(c.sums[0], fppsTargetTooLarge(FPPS_MAX_TARGET));
  for (int j = 1; j < kMomentSlots; ++j) EXPECT_EQ(c.sums[std::size_t(j)], 0) << "slot " << j;
}
#endif

// Every pointer argument has its own AXI bundle (the link config maps each to
// its own HBM pseudo-channel: one master cannot serve three banks).
TEST(FPPS_HLS_SUITE, EveryPointerHasItsOwnBundle) {
  std::ifstream in(FPPS_HLS_SOURCE);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::regex pragma("INTERFACE m_axi port = (\\w+) bundle = (\\w+)");
  std::set<std::string> ports, bundles;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), pragma); it != std::sregex_iterator(); ++it) {
    ports.insert((*it)[1]);
    EXPECT_TRUE(bundles.insert((*it)[2]).second) << "bundle " << (*it)[2] << " shared";
  }
  EXPECT_EQ(ports, (std::set<std::string>{"source", "tx", "ty", "tz", "partials", "best_index", "best_dist"}));
}

// Under synthesis every function the PE array calls is inlined (a row of a
// fully partitioned array passed to a function would become an array port),
// and the record it calls takes no normals pointer (none is ever passed).
TEST(FPPS_HLS_SUITE, WhatThePeArrayCallsIsInlinedUnderSynthesis) {
  const auto read = [](const std::string& name) {
    std::ifstream in(std::string(FPPS_KERNEL_DIR) + "/" + name);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string all = read("fpps_common.h") + read("fpps_moments.h") + read("fpps_pe_array.h");
  ASSERT_NE(all.find("fpps_pe_array_nn"), std::string::npos);
  for (const char* fn : {"fpps_move", "fpps_distance2", "fpps_add", "fpps_add_plane", "fpps_record_point"}) {
    const std::regex body(std::string("FPPS_FN \\w+ ") + fn + "\\([^)]*\\) \\{\\s*FPPS_HLS\\(INLINE\\)");
    EXPECT_TRUE(std::regex_search(all, body)) << fn << " is not marked FPPS_HLS(INLINE)";
  }
  const std::string pe = read("fpps_pe_array.h");
  EXPECT_NE(pe.find("fpps_record_point("), std::string::npos);
  EXPECT_EQ(pe.find("fpps_record("), std::string::npos)
      << "the PE array records point-to-point moments only (fpps_record_point)";
}

// The scalars are values, not pointers: XRT's set_arg copies the host's 16
// bytes into the argument, which an array parameter (an m_axi pointer in the
// Vitis flow) would read as an address.
template <typename R, typename... A>
constexpr std::size_t pointerArguments(R (*)(A...)) {
  return (std::size_t(std::is_pointer_v<A>) + ...);
}
static_assert(pointerArguments(&nn_accumulate) == 7, "nn_accumulate: exactly its 7 buffers are pointers");

}  // namespace
}  // namespace fpps
