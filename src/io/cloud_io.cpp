// Format dispatch by extension, the writers, and 4x4 matrix files.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "fpps/io.h"
#include "text_lines.h"

namespace fpps {
namespace {

std::string extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

void writeBytes(const std::string& path, const std::string& header, const std::string& body) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(path + ": cannot open for writing");
  out << header;
  out.write(body.data(), std::streamsize(body.size()));
  if (!out) throw IoError(path + ": write failed");
}

std::string packedFloats(const PointCloud& c, int per_point) {
  std::string body(c.size() * per_point * sizeof(float), '\0');
  for (std::size_t i = 0; i < c.size(); ++i) {
    float rec[4] = {c.data()[4 * i], c.data()[4 * i + 1], c.data()[4 * i + 2], 0.0f};
    std::memcpy(&body[i * per_point * sizeof(float)], rec, per_point * sizeof(float));
  }
  return body;
}

// A binary PCD's header for n points of the given 32-bit float fields.
std::string pcdHeader(const std::vector<const char*>& fields, std::size_t n) {
  std::string names, sizes, types, counts;
  for (const char* f : fields) {
    const char* gap = names.empty() ? "" : " ";
    names += gap + std::string(f), sizes += gap + std::string("4"), types += gap + std::string("F");
    counts += gap + std::string("1");
  }
  const std::string count = std::to_string(n);
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + names + "\nSIZE " + sizes + "\nTYPE " +
         types + "\nCOUNT " + counts + "\nWIDTH " + count + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + count +
         "\nDATA binary\n";
}

}  // namespace

PointCloud readCloud(const std::string& path) {
  const std::string ext = extension(path);
  if (ext == "bin") return parseKittiBin(readFileBytes(path), path);
  if (ext == "pcd") return parsePcd(readFileBytes(path), path);
  if (ext == "ply") return parsePly(readFileBytes(path), path);
  throw IoError(path + ": unknown point-cloud extension '." + ext + "' (use .bin, .pcd or .ply)");
}

std::vector<Eigen::Vector3f> readNormals(const std::string& path) {
  if (extension(path) != "pcd") throw IoError(path + ": normals are read from .pcd files (normal_x normal_y normal_z)");
  return parsePcdNormals(readFileBytes(path), path);
}

void writeCloud(const std::string& path, const PointCloud& cloud) {
  const std::string ext = extension(path), n = std::to_string(cloud.size());
  if (ext == "bin") return writeBytes(path, "", packedFloats(cloud, 4));  // reflectance 0
  if (ext == "pcd") return writeBytes(path, pcdHeader({"x", "y", "z"}, cloud.size()), packedFloats(cloud, 3));
  if (ext == "ply")
    return writeBytes(path,
                      "ply\nformat binary_little_endian 1.0\nelement vertex " + n +
                          "\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
                      packedFloats(cloud, 3));
  throw IoError(path + ": unknown point-cloud extension '." + ext + "' (use .bin, .pcd or .ply)");
}

void writeTimedScanPcd(const std::string& path, const PointCloud& cloud, const std::vector<float>& intensity,
                       const std::vector<float>& times) {
  if (intensity.size() != cloud.size() || times.size() != cloud.size())
    throw std::invalid_argument(path + ": " + std::to_string(intensity.size()) + " intensities and " +
                                std::to_string(times.size()) + " times for " + std::to_string(cloud.size()) +
                                " points");
  std::string body(cloud.size() * 5 * sizeof(float), '\0');
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float rec[5] = {cloud.data()[4 * i], cloud.data()[4 * i + 1], cloud.data()[4 * i + 2], intensity[i],
                          times[i]};
    std::memcpy(&body[i * sizeof rec], rec, sizeof rec);
  }
  writeBytes(path, pcdHeader({"x", "y", "z", "intensity", "time"}, cloud.size()), body);
}

Eigen::Matrix4f parseMatrix(const std::string& text, const std::string& name) {
  const auto words = text::split(text);
  if (words.size() != 12 && words.size() != 16)
    throw IoError(name + ": expected a 3x4 or 4x4 matrix (12 or 16 numbers), found " + std::to_string(words.size()) +
                  " values");
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  for (std::size_t i = 0; i < words.size(); ++i) {
    double v;
    if (!text::parseDouble(words[i], v) || !std::isfinite(v))
      throw IoError(name + ": matrix entry " + std::to_string(i + 1) + " ('" + words[i] + "') is not a finite number");
    T(int(i / 4), int(i % 4)) = float(v);
  }
  return T;
}

Eigen::Matrix4f readMatrix(const std::string& path) {
  return parseMatrix(readFileBytes(path, 1 << 20), path);
}

}  // namespace fpps
