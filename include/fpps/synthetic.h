#pragma once
// Synthetic street scenes for the built-in demo and the tests: no downloaded
// data needed. A scene is a fixed set of surfaces (ground with a curb, two
// facades with recesses, poles, parked cars); sampling it twice with
// different seeds gives two scans of the same world with different points.
#include <Eigen/Core>
#include <cstdint>

#include "fpps/point_cloud.h"

namespace fpps {

// `n` points drawn uniformly by area from the scene `scene_seed` (layout),
// with `noise` metres of Gaussian jitter, using `sample_seed`.
PointCloud sampleStreetScene(std::size_t n, std::uint64_t scene_seed, std::uint64_t sample_seed, float noise = 0.01f);

// A rigid motion from yaw/pitch/roll in radians and a translation in metres.
Eigen::Matrix4f rigidMotion(double yaw, double pitch, double roll, const Eigen::Vector3d& t);

}  // namespace fpps
