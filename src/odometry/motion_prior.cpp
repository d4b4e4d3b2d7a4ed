#include "fpps/motion_prior.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <sstream>

#include "fpps/io.h"
#include "io/text_lines.h"

namespace fpps {
namespace {

// How many numbers the first record line holds: 12 (KITTI) or 8 (TUM).
std::size_t firstRecordWidth(const std::string& text) {
  std::size_t pos = 0;
  std::string line;
  while (text::nextLine(text, pos, line)) {
    const auto w = text::split(line);
    if (!w.empty() && w[0][0] != '#') return w.size();
  }
  return 0;
}

}  // namespace

Pose interpolate(const Pose& a, const Pose& b, double s) {
  const Eigen::Quaterniond qa(Eigen::Matrix3d(a.topLeftCorner<3, 3>())), qb(Eigen::Matrix3d(b.topLeftCorner<3, 3>()));
  Pose P = Pose::Identity();
  P.topLeftCorner<3, 3>() = qa.slerp(s, qb).toRotationMatrix();
  P.topRightCorner<3, 1>() = (1 - s) * a.topRightCorner<3, 1>() + s * b.topRightCorner<3, 1>();
  return P;
}

Pose scaledMotion(const Pose& motion, double s) {
  return interpolate(Pose::Identity(), motion, s);
}

MotionPrior MotionPrior::read(const std::string& path, const Eigen::Matrix4d& velo_to_cam) {
  const std::string text = readFileBytes(path, std::size_t(1) << 30);
  std::vector<double> times;
  Trajectory poses;
  switch (firstRecordWidth(text)) {
    case 12:
      poses = parseKittiPoses(text, path);
      break;
    case 8:
      poses = parseTumPoses(text, path, &times);
      break;
    default:
      throw IoError(path + ": not a poses file (KITTI: 12 numbers a line; TUM: 'time tx ty tz qx qy qz qw')");
  }
  return MotionPrior(std::move(poses), std::move(times), velo_to_cam, path);
}

MotionPrior::MotionPrior(Trajectory poses, std::vector<double> times, const Eigen::Matrix4d& velo_to_cam,
                         std::string name)
    : poses_(std::move(poses)),
      times_(std::move(times)),
      tr_(velo_to_cam),
      tr_inverse_(velo_to_cam.inverse()),
      name_(std::move(name)) {
  if (poses_.size() < 2) throw IoError(name_ + ": a motion prior needs at least two poses");
  for (std::size_t i = 1; i < times_.size(); ++i)
    if (!(times_[i] > times_[i - 1]))
      throw IoError(name_ + ": pose times must increase (line " + std::to_string(i + 1) + ")");
}

Pose MotionPrior::at(std::size_t i, std::optional<double> t) const {
  if (times_.empty()) {
    if (i >= poses_.size())
      throw IoError(name_ + ": " + std::to_string(poses_.size()) + " poses, no prior for frame " + std::to_string(i));
    return poses_[i];
  }
  if (!t)
    throw IoError(name_ + ": timestamped poses, but frame " + std::to_string(i) +
                  " has no time (times.txt, or the recording's stamps)");
  if (*t < times_.front() || *t > times_.back()) {
    std::ostringstream s;
    s.precision(17);
    s << name_ << ": poses span times " << times_.front() << " to " << times_.back() << " s; frame " << i << " is at "
      << *t << " s";
    throw IoError(s.str());
  }
  const std::size_t k = std::size_t(std::upper_bound(times_.begin(), times_.end(), *t) - times_.begin());
  if (k >= times_.size()) return poses_.back();
  const double s = (*t - times_[k - 1]) / (times_[k] - times_[k - 1]);
  return interpolate(poses_[k - 1], poses_[k], s);
}

Pose MotionPrior::motion(std::size_t i, std::optional<double> t_previous, std::optional<double> t) const {
  if (i == 0) throw IoError(name_ + ": frame 0 has no motion before it");
  return tr_inverse_ * at(i - 1, t_previous).inverse() * at(i, t) * tr_;
}

}  // namespace fpps
