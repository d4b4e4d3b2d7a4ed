#pragma once
// The bounding box of an xyzw cloud, in one streamed pass that vectorises
// (the four lanes as one vector; w rides along), for the grid, the spatial
// order and the fixed-point bounds alike.
#include <cstddef>

#include "fpps/point_cloud.h"

namespace fpps {

struct PointBox {
  float lo[4] = {0, 0, 0, 0}, hi[4] = {0, 0, 0, 0};  // of x, y, z (and w); zeros when empty
  float probe = 0;                                   // NaN or inf where any coordinate is (min/max skip NaN)
};

PointBox pointBox(const PointCloud& cloud);

}  // namespace fpps
