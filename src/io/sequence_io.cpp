#include <dirent.h>
#include <sys/stat.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "fpps/io.h"
#include "fpps/sequence.h"
#include "text_lines.h"

namespace fpps {
namespace {

bool isDir(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool isFile(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::vector<std::string> listDir(const std::string& dir) {
  std::vector<std::string> names;
  DIR* d = ::opendir(dir.c_str());
  if (!d) throw IoError(dir + ": cannot list directory");
  while (dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    if (n != "." && n != "..") names.push_back(n);
  }
  ::closedir(d);
  std::sort(names.begin(), names.end());
  return names;
}

bool isScan(const std::string& name) {
  for (const char* ext : {".bin", ".pcd", ".ply"})
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ext) == 0) return true;
  return false;
}

std::string baseName(std::string p) {
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  const auto s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

Pose fromRow(const std::vector<double>& v, std::size_t at) {
  Pose P = Pose::Identity();
  for (int k = 0; k < 12; ++k) P(k / 4, k % 4) = v[at + k];
  return P;
}

std::vector<double> numbers(const std::vector<std::string>& words, const std::string& name, std::size_t line) {
  std::vector<double> v;
  for (const auto& w : words) {
    double x;
    if (!text::parseDouble(w, x) || !std::isfinite(x))
      throw IoError(name + ": line " + std::to_string(line) + ": '" + w + "' is not a finite number");
    v.push_back(x);
  }
  return v;
}

// Calls f(numbers, line_no) for each non-empty, non-comment line holding
// exactly `count` finite numbers; other lines are an IoError saying `expect`.
template <typename F>
void forEachRecord(const std::string& text, const std::string& name, std::size_t count, const char* expect, F&& f) {
  std::size_t pos = 0, line_no = 0;
  std::string line;
  while (text::nextLine(text, pos, line)) {
    ++line_no;
    const auto w = text::split(line);
    if (w.empty() || w[0][0] == '#') continue;
    if (w.size() != count)
      throw IoError(name + ": line " + std::to_string(line_no) + " has " + std::to_string(w.size()) +
                    " values, expected " + expect);
    f(numbers(w, name, line_no));
  }
}

}  // namespace

Pose Sequence::groundTruthMotion(std::size_t i, std::size_t j) const {
  const Trajectory& P = ground_truth.value();
  return velo_to_cam.inverse() * P.at(i).inverse() * P.at(j) * velo_to_cam;
}

bool isRosRecording(const std::string& path) {
  if (isDir(path)) return isFile(path + "/metadata.yaml");
  for (const char* ext : {".bag", ".mcap", ".db3"}) {
    const std::size_t n = std::strlen(ext);
    if (path.size() > n && path.compare(path.size() - n, n, ext) == 0) return true;
  }
  return false;
}

StampedScan Sequence::readScan(std::size_t i) const {
  if (reader) return reader(i);
  StampedScan scan;
  const std::string& path = scans.at(i);
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".pcd") == 0) {  // its points' times too, if it has them
    const std::string bytes = readFileBytes(path);
    scan.points = parsePcd(bytes, path);
    scan.times = parsePcdTimes(bytes, path);
  } else {
    scan.points = readCloud(path);
  }
  return scan;
}

Trajectory parseKittiPoses(const std::string& text, const std::string& name) {
  Trajectory poses;
  forEachRecord(text, name, 12, "a KITTI pose's 12",
                [&](const std::vector<double>& v) { poses.push_back(fromRow(v, 0)); });
  return poses;
}

Trajectory readKittiPoses(const std::string& path) {
  return parseKittiPoses(readFileBytes(path, 1u << 30), path);
}

void writeKittiPoses(const std::string& path, const Trajectory& poses) {
  std::ofstream out(path);
  if (!out) throw IoError(path + ": cannot open for writing");
  out << std::scientific << std::setprecision(9);
  for (const Pose& P : poses) {
    for (int k = 0; k < 12; ++k) out << (k ? " " : "") << P(k / 4, k % 4);
    out << "\n";
  }
  if (!out) throw IoError(path + ": write failed");
}

void writeTumPoses(const std::string& path, const Trajectory& poses, const std::vector<double>& times) {
  std::ofstream out(path);
  if (!out) throw IoError(path + ": cannot open for writing");
  out << std::fixed << std::setprecision(9);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Quaterniond q(Eigen::Matrix3d(poses[i].topLeftCorner<3, 3>()));
    const Eigen::Vector3d t = poses[i].topRightCorner<3, 1>();
    out << (i < times.size() ? times[i] : 0.1 * double(i)) << " " << t.x() << " " << t.y() << " " << t.z() << " "
        << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  }
  if (!out) throw IoError(path + ": write failed");
}

Trajectory readTumPoses(const std::string& path, std::vector<double>* times) {
  return parseTumPoses(readFileBytes(path, 1u << 30), path, times);
}

Trajectory parseTumPoses(const std::string& text, const std::string& name, std::vector<double>* times) {
  Trajectory poses;
  if (times) times->clear();
  forEachRecord(text, name, 8, "'time tx ty tz qx qy qz qw'", [&](const std::vector<double>& v) {
    if (times) times->push_back(v[0]);
    Pose P = Pose::Identity();
    P.topLeftCorner<3, 3>() = Eigen::Quaterniond(v[7], v[4], v[5], v[6]).normalized().toRotationMatrix();
    P.topRightCorner<3, 1>() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(P);
  });
  return poses;
}

Eigen::Matrix4d parseKittiCalibTr(const std::string& text, const std::string& name) {
  return findKittiCalibTr(text, name).value_or(Eigen::Matrix4d::Identity());
}

std::optional<Eigen::Matrix4d> findKittiCalibTr(const std::string& text, const std::string& name) {
  std::size_t pos = 0, line_no = 0;
  std::string line;
  while (text::nextLine(text, pos, line)) {
    ++line_no;
    auto w = text::split(line);
    if (w.empty() || w[0] != "Tr:") continue;
    w.erase(w.begin());
    if (w.size() != 12) throw IoError(name + ": the Tr line has " + std::to_string(w.size()) + " values, not 12");
    return fromRow(numbers(w, name, line_no), 0);
  }
  return std::nullopt;
}

std::vector<double> parseTimes(const std::string& text, const std::string& name) {
  std::vector<double> times;
  forEachRecord(text, name, 1, "one time", [&](const std::vector<double>& v) { times.push_back(v[0]); });
  return times;
}

Sequence readSequence(const std::string& dir_in, const SequenceOptions& options) {
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (!isDir(dir)) throw IoError(dir + ": not a directory");
  Sequence s;
  s.name = baseName(dir);
  const bool kitti = isDir(dir + "/velodyne");
  const std::string scan_dir = kitti ? dir + "/velodyne" : dir;
  for (const auto& n : listDir(scan_dir))
    if (isScan(n)) s.scans.push_back(scan_dir + "/" + n);
  if (s.scans.empty()) throw IoError(scan_dir + ": no .bin, .pcd or .ply scans");
  std::optional<Eigen::Matrix4d> tr;
  if (isFile(dir + "/calib.txt")) tr = findKittiCalibTr(readFileBytes(dir + "/calib.txt"), dir + "/calib.txt");
  s.velo_to_cam = options.velodyne_poses ? Eigen::Matrix4d::Identity() : tr.value_or(Eigen::Matrix4d::Identity());
  if (isFile(dir + "/times.txt")) s.times = parseTimes(readFileBytes(dir + "/times.txt"), dir + "/times.txt");
  const std::string poses = dir + "/../../poses/" + s.name + ".txt";
  if (kitti && isFile(poses)) {
    s.ground_truth = readKittiPoses(poses);
    if (s.ground_truth->size() < s.scans.size())
      throw IoError(poses + ": " + std::to_string(s.ground_truth->size()) + " poses for " +
                    std::to_string(s.scans.size()) + " scans");
    if (!tr && !options.velodyne_poses) {
      s.ground_truth.reset();
      s.ground_truth_warning = poses + " holds camera-frame poses, but " + dir +
                               "/calib.txt has no Tr line (Velodyne to camera): the ground truth is not used "
                               "(add the Tr line, or declare Velodyne-frame poses with --velodyne-poses)";
    }
  }
  return s;
}

std::vector<std::string> findSequences(const std::string& dir) {
  if (!isDir(dir)) throw IoError(dir + ": no such folder");
  if (isDir(dir + "/sequences")) {
    std::vector<std::string> out;
    for (const auto& n : listDir(dir + "/sequences"))
      if (isDir(dir + "/sequences/" + n)) out.push_back(dir + "/sequences/" + n);
    if (out.empty()) throw IoError(dir + "/sequences: no sequence folders");
    return out;
  }
  return {dir};
}

}  // namespace fpps
