#pragma once
// Point-cloud files: KITTI .bin (float32 x y z reflectance), PCD (ascii,
// binary, binary_compressed) and PLY (ascii, binary little-endian).
// Every reader checks sizes against the bytes present before allocating and
// throws fpps::IoError naming the file and the problem.
#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Chooses the format by extension (.bin, .pcd, .ply; case-insensitive).
PointCloud readCloud(const std::string& path);
void writeCloud(const std::string& path, const PointCloud& cloud);
// A binary PCD of x y z intensity time (a scan with each point's capture
// time, s, as parsePcdTimes reads it back); one intensity and time a point.
void writeTimedScanPcd(const std::string& path, const PointCloud& cloud, const std::vector<float>& intensity,
                       const std::vector<float>& times);

// Parsers over bytes already in memory; `name` appears in error messages.
PointCloud parseKittiBin(const std::string& bytes, const std::string& name);
PointCloud parsePcd(const std::string& bytes, const std::string& name);
PointCloud parsePly(const std::string& bytes, const std::string& name);

// Each point's capture time (s from the scan's earliest) from a PCD field
// named time, t, timestamp, time_stamp or offset_time (any numeric type; a
// span over 10 s is taken as nanoseconds); empty when there is none.
std::vector<float> parsePcdTimes(const std::string& bytes, const std::string& name);

// User-supplied normals for point-to-plane ICP: the normal_x normal_y
// normal_z fields of a PCD file (PCL's PointNormal and friends), one per
// point, in the file's point order (NaN where PCL had none). IoError if the
// file is not a .pcd or lacks the fields.
std::vector<Eigen::Vector3f> readNormals(const std::string& path);
std::vector<Eigen::Vector3f> parsePcdNormals(const std::string& bytes, const std::string& name);

// A 4x4 or 3x4 row-major matrix of whitespace-separated numbers.
Eigen::Matrix4f readMatrix(const std::string& path);
Eigen::Matrix4f parseMatrix(const std::string& text, const std::string& name);

// The whole file; IoError if missing, a directory, unreadable or over max_bytes.
std::string readFileBytes(const std::string& path, std::size_t max_bytes = std::size_t(1) << 32);

}  // namespace fpps
