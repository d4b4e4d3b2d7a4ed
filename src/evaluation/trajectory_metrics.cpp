#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "evaluation/svg_plot.h"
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

namespace {

// Top view at one scale on both axes, cropped to the paths with a margin:
// the ground plane is the two axes along which the ground truth spreads most
// (KITTI's camera frame: x and z; a Velodyne frame: x and y).
std::array<int, 2> groundPlane(const Trajectory& gt) {
  double spread[3];
  for (int a = 0; a < 3; ++a) {
    double lo = 1e300, hi = -1e300;
    for (const Pose& p : gt) lo = std::min(lo, p(a, 3)), hi = std::max(hi, p(a, 3));
    spread[a] = hi - lo;
  }
  const int up = int(std::min_element(spread, spread + 3) - spread);
  return up == 0 ? std::array<int, 2>{1, 2} : up == 1 ? std::array<int, 2>{0, 2} : std::array<int, 2>{0, 1};
}

std::string topView(const std::vector<NamedTrajectory>& estimates, const Trajectory& gt, std::size_t n,
                    double& bottom) {
  const std::array<int, 2> plane = groundPlane(gt);
  const int ax = plane[0], az = plane[1];
  double lo_x = 1e300, hi_x = -1e300, lo_z = 1e300, hi_z = -1e300;
  const auto extend = [&](const Trajectory& t) {
    for (std::size_t i = 0; i < n; ++i) {
      lo_x = std::min(lo_x, t[i](ax, 3)), hi_x = std::max(hi_x, t[i](ax, 3));
      lo_z = std::min(lo_z, t[i](az, 3)), hi_z = std::max(hi_z, t[i](az, 3));
    }
  };
  extend(gt);
  for (const auto& e : estimates) extend(e.poses);
  const double margin = 0.05 * std::max({hi_x - lo_x, hi_z - lo_z, 1.0});
  lo_x -= margin, hi_x += margin, lo_z -= margin, hi_z += margin;
  const double max_w = 560, max_h = 560, min_h = 160;
  const double scale = std::min(max_w / (hi_x - lo_x), max_h / (hi_z - lo_z));
  double w = (hi_x - lo_x) * scale, h = (hi_z - lo_z) * scale;
  if (h < min_h) {  // a straight drive: widen the thin direction rather than draw a sliver
    const double grow = (min_h / scale - (hi_z - lo_z)) / 2;
    lo_z -= grow, hi_z += grow, h = min_h;
  }
  const svg::Panel panel(80, 50, w, h, lo_x, hi_x, lo_z, hi_z);
  // One step for both axes: equal scale, equal tick spacing.
  const svg::Ticks coarse = svg::roundTicks(0, std::max(hi_x - lo_x, hi_z - lo_z), std::max(2, int(w / 70)));
  const auto multiples = [&](double lo, double hi) {
    svg::Ticks t{coarse.step, {}};
    for (double v = std::ceil(lo / t.step) * t.step; v <= hi; v += t.step) t.values.push_back(v);
    return t;
  };
  const svg::Ticks tx = multiples(lo_x, hi_x), tz = multiples(lo_z, hi_z);
  std::ostringstream s;
  static const char* names[] = {"x (m)", "y (m)", "z (m)"};
  s << panel.axes(tx, tz, names[ax], names[az]);
  std::vector<std::pair<std::string, const char*>> legend = {{"ground truth", "#222"}};
  const auto path = [&](const Trajectory& t) {
    std::vector<std::pair<double, double>> p;
    for (std::size_t i = 0; i < n; ++i) p.push_back({t[i](ax, 3), t[i](az, 3)});
    return p;
  };
  s << panel.polyline(path(gt), "#222", "ground truth", 2.5);
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    s << panel.polyline(path(estimates[k].poses), svg::seriesColour(int(k)), estimates[k].name);
    legend.push_back({estimates[k].name, svg::seriesColour(int(k))});
  }
  s << panel.legend(legend);
  bottom = panel.top() + panel.height();
  return s.str();
}

// Translation error of each frame-to-frame motion, in centimetres, by frame.
std::string errorStrip(const std::vector<NamedTrajectory>& estimates, const Trajectory& gt, double top) {
  std::vector<std::vector<FrameError>> errors;
  double worst = 0;
  for (const auto& e : estimates) {
    errors.push_back(relativePoseErrors(e.poses, gt));
    for (const auto& f : errors.back()) worst = std::max(worst, 100 * f.translation_m);
  }
  const std::size_t frames = errors.front().size();
  const double step = svg::roundTicks(0, std::max(worst, 0.1), 5).step;
  const double y_top = std::ceil(std::max(worst, 0.1) / step - 1e-9) * step;  // the axis ends on a tick
  const svg::Ticks ty = svg::roundTicks(0, y_top, 5);
  const svg::Panel panel(80, top, 560, 180, 0, double(std::max<std::size_t>(frames, 2) - 1), 0, y_top);
  std::ostringstream s;
  s << svg::text(80, top - 10, "per-frame translation error (frame i to i+1)")
    << panel.axes(svg::roundTicks(0, double(std::max<std::size_t>(frames, 2) - 1), 8), ty, "frame", "error (cm)");
  for (std::size_t k = 0; k < errors.size(); ++k) {
    std::vector<std::pair<double, double>> p;
    for (std::size_t i = 0; i < errors[k].size(); ++i) p.push_back({double(i), 100 * errors[k][i].translation_m});
    s << panel.polyline(p, svg::seriesColour(int(k)), estimates[k].name, 1.5);
  }
  return s.str();
}

}  // namespace

std::string trajectoryPlotSvg(const std::vector<NamedTrajectory>& estimates, const Trajectory& gt,
                              const std::string& title) {
  if (estimates.empty()) throw std::invalid_argument("fpps: a trajectory plot needs at least one estimate");
  std::size_t n = gt.size();
  for (const auto& e : estimates) {
    checkSizes(e.poses, gt);
    n = std::min(n, e.poses.size());
  }
  std::vector<NamedTrajectory> common;  // the frames every estimate has
  for (const auto& e : estimates) common.push_back({e.name, Trajectory(e.poses.begin(), e.poses.begin() + long(n))});
  double bottom = 0;
  const std::string view = topView(common, gt, n, bottom);
  const std::string strip = n > 1 ? errorStrip(common, gt, bottom + 80) : "";
  const double height = bottom + (n > 1 ? 80 + 180 + 60 : 60);
  return svg::document(680, height, svg::text(80, 28, title, "font-size='15'") + view + strip);
}

}  // namespace fpps
