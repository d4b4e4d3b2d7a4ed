#pragma once
// Sequences of scans: KITTI odometry's layout (sequences/NN/velodyne/*.bin,
// calib.txt with Tr, times.txt, poses/NN.txt two levels up) or a plain
// folder of .bin/.pcd/.ply scans; and the pose files that go with them.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

using Pose = Eigen::Matrix4d;
using Trajectory = std::vector<Pose>;

// One scan as a sequence hands it over.
struct StampedScan {
  PointCloud points;
  std::vector<float> times;              // each point's capture time (s, any origin), or empty: unknown
  std::optional<std::int64_t> stamp_ns;  // the scan's stamp, where the source has one
};

struct Sequence {
  std::string name;                                           // "07", or the folder's name
  std::vector<std::string> scans;                             // in frame order
  Eigen::Matrix4d velo_to_cam = Eigen::Matrix4d::Identity();  // calib.txt's Tr (identity if absent)
  std::vector<double> times;                                  // seconds, when times.txt exists
  std::optional<Trajectory> ground_truth;                     // camera-frame poses (KITTI), when poses/NN.txt exists
  // Why poses/NN.txt was set aside ("" if it was not): camera-frame poses
  // with no Tr to relate them to the Velodyne would give errors in the wrong frame.
  std::string ground_truth_warning;

  // Motion of the Velodyne from frame j to frame i, i.e. the transform that
  // maps scan j's points into scan i's frame: inv(Tr) inv(P_i) P_j Tr.
  Pose groundTruthMotion(std::size_t i, std::size_t j) const;

  // Where scans come from when not from the files in `scans` (a frame
  // stream: in frame order, each once); `scans` then holds one empty name a frame.
  std::function<StampedScan(std::size_t)> reader;
  // Scan i: reader's, or the file scans[i].
  StampedScan readScan(std::size_t i) const;
};

struct SequenceOptions {
  // poses/NN.txt are already Velodyne-frame poses (Tr = identity), whatever calib.txt says.
  bool velodyne_poses = false;
};

// Reads a KITTI sequence directory (with velodyne/) or a folder of scans.
// Throws IoError naming what is missing or malformed. Ground truth without a
// Tr line in calib.txt is set aside (ground_truth_warning says so) unless
// the options declare Velodyne-frame poses.
Sequence readSequence(const std::string& dir, const SequenceOptions& options = {});
// The sequence directories under a KITTI dataset root (root/sequences/NN),
// or {dir} itself when it is a sequence or a folder of scans; IoError when
// dir is no folder at all.
std::vector<std::string> findSequences(const std::string& dir);

// A ROS 1 bag (.bag), a ROS 2 bag (a folder with metadata.yaml, or its .db3
// or .mcap file) or a bare .mcap, by name; read by the Python package.
bool isRosRecording(const std::string& path);

// KITTI pose files: one 3x4 row-major matrix per line.
Trajectory parseKittiPoses(const std::string& text, const std::string& name);
Trajectory readKittiPoses(const std::string& path);
void writeKittiPoses(const std::string& path, const Trajectory& poses);
// TUM: "time tx ty tz qx qy qz qw" per line.
void writeTumPoses(const std::string& path, const Trajectory& poses, const std::vector<double>& times);
// `times`, if given, receives each pose's time.
Trajectory readTumPoses(const std::string& path, std::vector<double>* times = nullptr);
Trajectory parseTumPoses(const std::string& text, const std::string& name, std::vector<double>* times = nullptr);
// calib.txt's "Tr:" line (12 numbers); identity when the file has none.
Eigen::Matrix4d parseKittiCalibTr(const std::string& text, const std::string& name);
// The same, or nothing when the file has no Tr line.
std::optional<Eigen::Matrix4d> findKittiCalibTr(const std::string& text, const std::string& name);
std::vector<double> parseTimes(const std::string& text, const std::string& name);

}  // namespace fpps
