#include "fpps/scan_range.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace fpps {

double rangeQuantile(const PointCloud& scan, double q) {
  if (!(q >= 0 && q <= 1)) throw std::invalid_argument("fpps: a range quantile must be in [0, 1]");
  constexpr std::size_t kMostPoints = 4096;
  const std::size_t stride = std::max<std::size_t>(1, scan.size() / kMostPoints);
  std::vector<float> ranges;
  ranges.reserve(scan.size() / stride + 1);
  for (std::size_t i = 0; i < scan.size(); i += stride)
    if (scan.isFinite(i)) ranges.push_back(scan.point(i).norm());
  if (ranges.empty()) return 0;
  const auto at = ranges.begin() + long(std::lround(q * double(ranges.size() - 1)));
  std::nth_element(ranges.begin(), at, ranges.end());
  return *at;
}

}  // namespace fpps
