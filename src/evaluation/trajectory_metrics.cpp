#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "fpps/evaluation.h"

namespace fpps {
namespace {

void checkSizes(const Trajectory& a, const Trajectory& b) {
  if (a.empty() || a.size() > b.size())
    throw std::invalid_argument("fpps: " + std::to_string(a.size()) + " estimated poses against " +
                                std::to_string(b.size()) + " ground-truth poses");
}

// Stored as the devkit stores them (vector<float>), so that segment ends fall
// on the same frames.
std::vector<float> pathDistances(const Trajectory& gt) {
  std::vector<float> d(gt.size(), 0.0f);
  for (std::size_t i = 1; i < gt.size(); ++i)
    d[i] = float(double(d[i - 1]) + (gt[i].topRightCorner<3, 1>() - gt[i - 1].topRightCorner<3, 1>()).norm());
  return d;
}

}  // namespace

double rotationAngleDeg(const Pose& T) {
  // The devkit's acos((trace(R) - 1) / 2), written as atan2(sin, cos) with the
  // sine from the skew part: the same angle, but well conditioned near zero,
  // where acos turns float round-off in R into hundredths of a degree.
  const double c = 0.5 * (T(0, 0) + T(1, 1) + T(2, 2) - 1.0);
  const Eigen::Vector3d skew(T(2, 1) - T(1, 2), T(0, 2) - T(2, 0), T(1, 0) - T(0, 1));
  return std::atan2(0.5 * skew.norm(), c) * 180.0 / M_PI;
}

std::vector<double> defaultSegmentLengths(const Trajectory& gt) {
  const double total = gt.empty() ? 0 : pathDistances(gt).back();
  if (total > 100) return {100, 200, 300, 400, 500, 600, 700, 800};
  return {10, 20, 30, 40, 50};
}

KittiMetric kittiOdometryError(const Trajectory& est, const Trajectory& gt_all, const std::vector<double>& lengths) {
  checkSizes(est, gt_all);
  const Trajectory gt(gt_all.begin(), gt_all.begin() + long(est.size()));
  const std::vector<float> dist = pathDistances(gt);
  KittiMetric m;
  m.lengths = lengths;
  for (std::size_t first = 0; first < gt.size(); first += 10) {  // the devkit's step size
    for (double len : lengths) {
      // The devkit's lastFrameFromSegmentLength: the first frame strictly
      // beyond len, compared in float.
      std::size_t last = first;
      while (last < gt.size() && !(dist[last] > dist[first] + float(len))) ++last;
      if (last >= gt.size()) continue;
      const Pose dg = gt[first].inverse() * gt[last], de = est[first].inverse() * est[last];
      const Pose e = de.inverse() * dg;
      m.translation_percent += e.topRightCorner<3, 1>().norm() / len;
      m.rotation_deg_per_m += rotationAngleDeg(e) / len;
      ++m.segments;
    }
  }
  if (m.segments) {
    m.translation_percent *= 100.0 / double(m.segments);
    m.rotation_deg_per_m /= double(m.segments);
  }
  return m;
}

double absoluteTrajectoryError(const Trajectory& est, const Trajectory& gt) {
  checkSizes(est, gt);
  double sum = 0;
  const Pose e0 = est[0].inverse(), g0 = gt[0].inverse();
  for (std::size_t i = 0; i < est.size(); ++i)
    sum += ((e0 * est[i]).topRightCorner<3, 1>() - (g0 * gt[i]).topRightCorner<3, 1>()).squaredNorm();
  return std::sqrt(sum / double(est.size()));
}

std::vector<FrameError> relativePoseErrors(const Trajectory& est, const Trajectory& gt) {
  checkSizes(est, gt);
  std::vector<FrameError> out;
  for (std::size_t i = 0; i + 1 < est.size(); ++i) {
    const Pose e = (gt[i].inverse() * gt[i + 1]).inverse() * (est[i].inverse() * est[i + 1]);
    out.push_back({e.topRightCorner<3, 1>().norm(), rotationAngleDeg(e)});
  }
  return out;
}

std::string trajectoryPlotSvg(const Trajectory& est, const Trajectory& gt, const std::string& title) {
  checkSizes(est, gt);
  const std::size_t n = est.size();
  double lo_x = 1e300, hi_x = -1e300, lo_z = 1e300, hi_z = -1e300;
  for (const Trajectory* t : {&est, &gt})
    for (std::size_t i = 0; i < n; ++i) {
      lo_x = std::min(lo_x, (*t)[i](0, 3));
      hi_x = std::max(hi_x, (*t)[i](0, 3));
      lo_z = std::min(lo_z, (*t)[i](2, 3));
      hi_z = std::max(hi_z, (*t)[i](2, 3));
    }
  const double span = std::max({hi_x - lo_x, hi_z - lo_z, 1.0}), W = 560, M = 40;
  // Equal scales on both axes, the trajectories centred in the box.
  const double mid_x = 0.5 * (lo_x + hi_x), mid_z = 0.5 * (lo_z + hi_z), scale = 0.9 * W / span;
  auto px = [&](double x) { return M + W / 2 + (x - mid_x) * scale; };
  auto pz = [&](double z) { return M + W / 2 - (z - mid_z) * scale; };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='640' height='900' font-family='sans-serif' font-size='13'>\n"
    << "<rect width='100%' height='100%' fill='white'/>\n<text x='" << M << "' y='24' font-size='16'>" << title
    << "</text>\n<rect x='" << M << "' y='" << M << "' width='" << W << "' height='" << W
    << "' fill='none' stroke='#ccc'/>\n";
  const std::tuple<const Trajectory*, const char*, const char*, int> lines[] = {{&gt, "#222", "ground truth", 60},
                                                                                {&est, "#d62728", "fpps", 78}};
  for (const auto& [t, color, name, y] : lines) {
    s << "<polyline fill='none' stroke='" << color << "' stroke-width='2' points='";
    for (std::size_t i = 0; i < n; ++i) s << px((*t)[i](0, 3)) << "," << pz((*t)[i](2, 3)) << " ";
    s << "'/>\n<text x='" << M + 10 << "' y='" << y << "' fill='" << color << "'>" << name << "</text>\n";
  }
  s << "<text x='" << M << "' y='" << M + W + 18 << "'>top view (x, z), box side " << span << " m</text>\n";
  // Per-frame translation error of the frame-to-frame motion.
  const auto errors = relativePoseErrors(est, gt);
  double top = 1e-3;
  for (const auto& e : errors) top = std::max(top, e.translation_m);
  const double y0 = 660, H = 200;
  s << "<text x='" << M << "' y='" << y0 - 8 << "'>per-frame translation error (max " << top * 100
    << " cm)</text>\n<rect x='" << M << "' y='" << y0 << "' width='" << W << "' height='" << H
    << "' fill='none' stroke='#ccc'/>\n<polyline fill='none' stroke='#1f77b4' stroke-width='1.5' points='";
  for (std::size_t i = 0; i < errors.size(); ++i)
    s << M + W * double(i) / double(std::max<std::size_t>(errors.size() - 1, 1)) << ","
      << y0 + H - errors[i].translation_m / top * H << " ";
  s << "'/>\n</svg>\n";
  return s.str();
}

}  // namespace fpps
