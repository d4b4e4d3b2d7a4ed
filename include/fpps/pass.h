#pragma once
// One pass of ICP on a backend: transform the source by T, find each point's
// exact nearest target point within the maximum distance, and accumulate
// the cost's fixed-point sums over those correspondences.
#include <Eigen/Core>

#include "fpps/moments.h"
#include "fpps/plane_system.h"

namespace fpps {

// The passes a backend may fuse, by an explicit id (the kernels' FPPS_COST_*):
// point-to-point's moments, which every backend fuses, and point-to-plane's
// system. A cost a backend does not fuse is summed on the host from
// Backend::correspondences (the host adapter).
enum class FusedCost : int { Moments = 0, PointToPlane = 1 };

struct Pass {
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  double max_squared_distance = 1.0;
  FusedCost cost = FusedCost::Moments;
  PlaneScales plane{};  // point-to-plane: the sums' fixed-point scales (PlaneScales::choose)
};

// What a pass gives back, by cost.
struct PassSums {
  Moments moments;    // point-to-point
  PlaneSums plane{};  // point-to-plane: addPlane's layout and scales
};

}  // namespace fpps
