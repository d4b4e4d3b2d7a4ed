#pragma once
// Device backends read back each source point's match (index, squared
// distance); the inliers among them are the correspondences.
#include <cstddef>
#include <vector>

#include "fpps/moments.h"

namespace fpps {

inline Correspondences inlierCorrespondences(const std::vector<int>& index, const std::vector<float>& dist,
                                             std::size_t n_target, float limit) {
  Correspondences out;
  for (std::size_t i = 0; i < index.size(); ++i)
    if (index[i] >= 0 && std::size_t(index[i]) < n_target && dist[i] <= limit)
      out.push_back({std::uint32_t(i), std::uint32_t(index[i]), dist[i]});
  return out;
}

}  // namespace fpps
