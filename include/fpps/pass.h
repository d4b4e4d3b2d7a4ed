#pragma once
// One pass of ICP on a backend: transform the source by T, find each point's
// exact nearest target point within the maximum distance, and accumulate
// the cost's fixed-point sums over those correspondences.
#include <Eigen/Core>

#include "fpps/icp_settings.h"
#include "fpps/moments.h"
#include "fpps/plane_system.h"

namespace fpps {

struct Pass {
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  double max_squared_distance = 1.0;
  Method cost = Method::PointToPoint;
  PlaneScales plane{};  // point-to-plane: the sums' fixed-point scales (PlaneScales::choose)
};

// What a pass gives back, by cost.
struct PassSums {
  Moments moments;    // point-to-point
  PlaneSums plane{};  // point-to-plane: addPlane's layout and scales
};

}  // namespace fpps
