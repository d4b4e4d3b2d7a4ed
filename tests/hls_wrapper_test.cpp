// The HLS C++ top function (kernels/hls/nn_accumulate_hls.cpp), compiled here
// as plain C++, gives the reference's sums and per-point matches bit for bit.
#include <gtest/gtest.h>

#include <limits>

#include "backend/padded_target.h"
#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"
#include "fpps/synthetic.h"

extern "C" void nn_accumulate(const float* source, unsigned n_source, const float* tx, const float* ty, const float* tz,
                              unsigned n_blocks, const float r0[4], const float r1[4], const float r2[4],
                              const float origin[4], const float scales[4], std::int64_t* partials, int* best_index,
                              float* best_dist);

namespace fpps {
namespace {

TEST(HlsWrapper, MatchesTheReferenceBitForBit) {
  const PointCloud target = sampleStreetScene(3000, 5, 1), source = sampleStreetScene(333, 5, 2);
  const Eigen::Matrix4f T = rigidMotion(0.02, 0.01, 0, {0.2, -0.1, 0.05});
  MomentBounds bounds;
  bounds.setTarget(target);
  bounds.setSource(source);
  const FixedPointScales k = bounds.scales(T, 1.0);
  const auto xyz = paddedTarget(target);
  float rows[3][4];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) rows[r][c] = T(r, c);
  const float origin[4] = {k.origin.x(), k.origin.y(), k.origin.z(), 0};
  const float scales[4] = {k.linear, k.product, k.squared, floatThreshold(1.0)};
  FixedPointSums sums{};
  std::vector<int> best(source.size());
  std::vector<float> dist(source.size());
  nn_accumulate(source.data(), unsigned(source.size()), xyz[0].data(), xyz[1].data(), xyz[2].data(),
                unsigned(xyz[0].size() / kTargetBlock), rows[0], rows[1], rows[2], origin, scales, sums.data(),
                best.data(), dist.data());
  const Moments hls = toMoments(sums, k);
  auto flann = makeBackend("flann");
  flann->setTarget(target);
  flann->setSource(source);
  const Moments ref = flann->accumulate(T, 1.0);
  EXPECT_GT(ref.count, 100u);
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
    ASSERT_EQ(best[i], int(all[i].target_index)) << "source " << i;
    ASSERT_EQ(dist[i], all[i].squared_distance) << "source " << i;
  }
}

}  // namespace
}  // namespace fpps
