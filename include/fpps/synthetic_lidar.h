#pragma once
// A simulated Velodyne HDL-64E (or a VLP-16, an OS-128) driving through a
// procedural street (or a corridor): the built-in data for odometry,
// benchmarks and tests. 64 beams from +2 to -24.9 degrees, 0.1728-degree
// azimuth steps, 10 Hz, 120 m range, 2 cm range noise and 3% dropouts,
// mounted 1.73 m above the road; ray-cast against
// ground with a gentle slope, curbs, facades with recesses, poles, parked
// cars, trees and walls along a trajectory with straights and turns at
// 0.5-1.2 m per frame. Deterministic for a seed (given this standard library).
#include <cstdint>
#include <string>
#include <vector>

#include "fpps/point_cloud.h"
#include "fpps/sequence.h"

namespace fpps {

enum class SyntheticSensor {
  Hdl64,    // Velodyne HDL-64E: 64 beams, +2 to -24.9 degrees, 2083 azimuths, 120 m
  Vlp16,    // Velodyne VLP-16: 16 beams, +-15 degrees, 1800 azimuths (0.2 degrees), 100 m
  Os128,    // Ouster OS-128: 128 beams, +-22.5 degrees, 1024 azimuths, 120 m; organized, 128 rows of
            // 1024, with missing returns as (0, 0, 0) as Ouster's driver writes them
  Rosette,  // a Livox Avia-like solid-state sensor: 70.4 x 77.2 degrees looking forward, 5000 rays a
            // scan along a rosette (two counter-rotating prisms) that never repeats, no rings, 190 m
};
enum class SyntheticScene {
  Street,    // the procedural street
  Corridor,  // a long straight corridor, 3.2 m wide and 3 m high, of bare walls: little fixes
             // the position along it
};
// "hdl64", "vlp16", "os128", "rosette"; "street", "corridor" (std::invalid_argument otherwise).
SyntheticSensor syntheticSensor(const std::string& name);
SyntheticScene syntheticScene(const std::string& name);

struct SyntheticLidarOptions {
  std::size_t frames = 100;
  SyntheticSensor sensor = SyntheticSensor::Hdl64;
  SyntheticScene scene = SyntheticScene::Street;
  std::uint64_t seed = 1;
  double range_noise = 0.02;  // metres, 1 sigma
  double dropout = 0.03;      // fraction of returns lost
  // Each frame's heading off the road's by this much, to the left and right
  // in turn (a sensor swung by hand): motion that constant velocity mispredicts.
  double heading_swing_deg = 0;
  // The sensor moves while it sweeps (as a spinning LiDAR does): each ray
  // leaves from where the sensor is at its capture time, on the motion from
  // the previous frame's pose to this one's. Off: every ray from the pose.
  bool moving_sweep = false;
  // Where the sweep starts (degrees of azimuth, turning clockwise as the
  // HDL-64E does): 180, behind, is KITTI's, whose azimuth times deskew assumes.
  double sweep_start_deg = 180;
};

struct SyntheticSequence {
  std::vector<PointCloud> scans;          // Velodyne frame: x forward, y left, z up
  std::vector<float> reflectance;         // of all points, scan after scan
  std::vector<std::vector<float>> times;  // per scan, each point's capture time (s, 0 to 0.1 within the sweep)
  Trajectory velodyne_poses;              // world <- Velodyne at each frame; frame 0 is the identity
};

SyntheticSequence simulateLidarSequence(const SyntheticLidarOptions& options);

// Writes KITTI's layout under root: sequences/NN/velodyne/NNNNNN.bin (a
// moving sweep: NNNNNN.pcd, x y z intensity time, each point's capture time),
// sequences/NN/calib.txt (Tr), sequences/NN/times.txt, poses/NN.txt (camera
// frame, P_i = Tr V_i Tr^-1). Returns the sequence directory.
std::string writeSyntheticKitti(const std::string& root, const std::string& sequence,
                                const SyntheticLidarOptions& options);

// KITTI's usual Velodyne-to-camera extrinsic (used for synthetic sequences).
Eigen::Matrix4d syntheticVeloToCam();

}  // namespace fpps
