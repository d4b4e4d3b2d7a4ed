#include "fpps/finite_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "cloud/for_each_part.h"
#include "cloud/kernel_math.h"
#include "cloud/stream_prefetch.h"

namespace fpps {
namespace {

std::uint32_t bits(float v) {
  return kernel::fpps_bit_cast<std::uint32_t>(v);
}

}  // namespace

void FiniteCloud::set(PointCloud&& cloud, const char* what) {
  set(std::make_shared<const PointCloud>(std::move(cloud)), what);
}

void FiniteCloud::set(const PointCloud& cloud, const char* what) {
  // A frame's copy into the last frame's memory: no fresh pages to fault in.
  const long holders = given_ == copy_ ? 2 : 1;
  if (!copy_ || copy_.use_count() != holders || &cloud == copy_.get()) {
    set(std::make_shared<const PointCloud>(cloud), what);
    copy_ = std::const_pointer_cast<PointCloud>(given_);
    return;
  }
  given_.reset();
  *copy_ = cloud;
  set(copy_, what);
}

void FiniteCloud::set(std::shared_ptr<const PointCloud> cloud, const char* what) {
  if (!cloud) throw std::invalid_argument(std::string("fpps: null ") + what + " cloud");
  given_ = std::move(cloud);
  survey(what);
}

void FiniteCloud::survey(const char* what) {
  finite_ = PointCloud();
  kept_.clear();
  const std::size_t n = given_->size();
  const float* p = given_->data();
  // Non-negative floats order as their bits: integer maxima, so the pass
  // vectorises; maxima and flags are the same in any split into parts.
  std::uint32_t part_abs[kMostParts], part_sq[kMostParts], part_bad[kMostParts];
  const int parts = forEachPart(n, [&](std::size_t from, std::size_t to, int part) {
    const float* r = p + 4 * from;
    std::uint32_t max_abs = 0, max_sq = 0, any_non_finite = 0;
    forEachPointStreamed(r, to - from, [&](std::size_t i) {
      const float* q = r + 4 * i;
      const float probe = q[0] * 0.0f + q[1] * 0.0f + q[2] * 0.0f;  // NaN where a coordinate is NaN or inf
      const std::uint32_t ok = probe == 0.0f;
      const std::uint32_t a = std::max({bits(q[0]) & 0x7fffffffu, bits(q[1]) & 0x7fffffffu, bits(q[2]) & 0x7fffffffu});
      const std::uint32_t sq = bits(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      any_non_finite |= 1 - ok;
      max_abs = std::max(max_abs, ok * a);
      max_sq = std::max(max_sq, ok * sq);
    });
    part_abs[part] = max_abs, part_sq[part] = max_sq, part_bad[part] = any_non_finite;
  });
  std::uint32_t max_abs = 0, max_sq = 0, any_non_finite = 0;
  for (int q = 0; q < parts; ++q) {
    max_abs = std::max(max_abs, part_abs[q]);
    max_sq = std::max(max_sq, part_sq[q]);
    any_non_finite |= part_bad[q];
  }
  all_finite_ = any_non_finite == 0;
  if (!all_finite_) finite_ = finitePoints(*given_, &kept_);
  max_norm_ = std::sqrt(
      kernel::fpps_bit_cast<float>(max_sq));  // == the largest point.norm(): sqrt is monotone and correctly rounded
  if (kernel::fpps_bit_cast<float>(max_abs) <= 1e6f) return;
  // Float coordinates this far from zero cannot resolve a centimetre.
  const PointCloud& f = finite();
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f.point(i).cwiseAbs().maxCoeff() > 1e6f)
      throw std::invalid_argument(std::string("fpps: ") + what + " point " + std::to_string(i) +
                                  " lies over 1e6 m from the origin; float coordinates cannot resolve it "
                                  "(subtract a local origin first)");
}

}  // namespace fpps
