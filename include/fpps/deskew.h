#pragma once
// Motion compensation of a spinning LiDAR's scan. A point's capture time
// follows its azimuth: KITTI's HDL-64E turns once per scan, starting and
// ending behind the car, so t = (1 - atan2(y, x) / pi) / 2 in [0, 1], 0.5
// straight ahead; drivers that record each point's time say it exactly. Each
// point is moved to where the sensor was at mid-scan.
#include <vector>

#include "fpps/point_cloud.h"
#include "fpps/sequence.h"

namespace fpps {

// Capture times in [0, 1] of every point from its azimuth (NaN stays NaN).
std::vector<float> azimuthTimes(const PointCloud& scan);

// Capture times in [0, 1] over the sweep for the points of `scan`: the given
// times (one per point of the scan they were taken with; `kept`, if not empty,
// the indices of scan's points among them) from the earliest to the latest,
// or azimuthTimes(scan) when none are given.
std::vector<float> captureTimes(const PointCloud& scan, const std::vector<float>& times,
                                const std::vector<std::size_t>& kept);

// `motion` is the sensor's motion over one scan (it maps the scan's points
// into the previous scan's frame, as odometry's frame motions do); a point
// taken at time t is moved by the fraction (t - 0.5) of it (rotation about
// its axis, translation along its line: exact to first order).
PointCloud deskew(const PointCloud& scan, const std::vector<float>& times, const Pose& motion);

}  // namespace fpps
