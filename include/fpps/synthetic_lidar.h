#pragma once
// A simulated Velodyne HDL-64E driving through a procedural street: the
// built-in data for odometry, benchmarks and tests. 64 beams from +2 to
// -24.9 degrees, 0.1728-degree azimuth steps, 10 Hz, 120 m range, 2 cm range
// noise and 3% dropouts, mounted 1.73 m above the road; ray-cast against
// ground with a gentle slope, curbs, facades with recesses, poles, parked
// cars, trees and walls along a trajectory with straights and turns at
// 0.5-1.2 m per frame. Deterministic for a seed (given this standard library).
#include <cstdint>
#include <string>
#include <vector>

#include "fpps/point_cloud.h"
#include "fpps/sequence.h"

namespace fpps {

struct SyntheticLidarOptions {
  std::size_t frames = 100;
  std::uint64_t seed = 1;
  double range_noise = 0.02;  // metres, 1 sigma
  double dropout = 0.03;      // fraction of returns lost
  // Each frame's heading off the road's by this much, to the left and right
  // in turn (a sensor swung by hand): motion that constant velocity mispredicts.
  double heading_swing_deg = 0;
};

struct SyntheticSequence {
  std::vector<PointCloud> scans;   // Velodyne frame: x forward, y left, z up
  std::vector<float> reflectance;  // of all points, scan after scan
  Trajectory velodyne_poses;       // world <- Velodyne at each frame; frame 0 is the identity
};

SyntheticSequence simulateLidarSequence(const SyntheticLidarOptions& options);

// Writes KITTI's layout under root: sequences/NN/velodyne/NNNNNN.bin,
// sequences/NN/calib.txt (Tr), sequences/NN/times.txt, poses/NN.txt (camera
// frame, P_i = Tr V_i Tr^-1). Returns the sequence directory.
std::string writeSyntheticKitti(const std::string& root, const std::string& sequence,
                                const SyntheticLidarOptions& options);

// KITTI's usual Velodyne-to-camera extrinsic (used for synthetic sequences).
Eigen::Matrix4d syntheticVeloToCam();

}  // namespace fpps
