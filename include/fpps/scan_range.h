#pragma once
// How far a scan reaches: the quantiles of its points' distances from the
// sensor. Odometry reads its parameters from them instead of assuming a
// KITTI-sized scene (a rotation error moves a far point by range x angle).
#include "fpps/point_cloud.h"

namespace fpps {

// The q-quantile (0..1) of the finite points' ranges |p| (m), from at most
// 4096 of them evenly strided (the same points for the same scan); 0 for a
// scan without finite points.
double rangeQuantile(const PointCloud& scan, double q);

}  // namespace fpps
