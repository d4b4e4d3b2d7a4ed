#pragma once
// Source points in an order that keeps a search's memory traffic local.
#include <cstdint>
#include <vector>

#include "cloud/point_box.h"
#include "fpps/point_cloud.h"

namespace fpps {

// The points' indices in Morton (Z-curve) order: queries visited in this
// order touch neighbouring cells one after another, so the grid stays in
// cache. The order changes nothing in the results (sums are integers).
std::vector<std::uint32_t> spatialOrder(const PointCloud& points, const PointBox& box);  // box: pointBox(points)

}  // namespace fpps
