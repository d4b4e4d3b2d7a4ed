#include "fpps/synthetic_lidar.h"

#include <sys/stat.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

#include "fpps/io.h"

namespace fpps {
namespace {

constexpr double kSensorHeight = 1.73, kPi = 3.14159265358979323846;

struct SensorModel {
  int beams, azimuths;
  double top_deg, span_deg, max_range;  // elevations from top_deg down by span_deg
  bool organized;                       // every ray a point, missing returns at (0, 0, 0), rows by beam
};

// The rosette's field of view (degrees, full width), rays a scan and prism rates (turns a scan,
// in a ratio that never repeats: the pattern goes on from scan to scan).
constexpr double kRosetteAzimuthDeg = 70.4, kRosetteElevationDeg = 77.2, kRosetteRange = 190.0;
constexpr int kRosetteRays = 5000;
constexpr double kRosettePrism1 = 7.3, kRosettePrism2 = -11.9 * 1.0007;

// A ray's direction in the sensor frame, its azimuth (for culling) and capture time (0..1 of the scan).
struct RayDirection {
  Eigen::Vector3d local;
  double azimuth, capture;
  int row, column;  // an organized sensor's cell
};

// Ray k of scan `frame` along the rosette: the sum of two counter-rotating
// unit vectors, scaled to the field of view.
RayDirection rosetteRay(std::size_t frame, int k) {
  const double t = double(frame) + double(k) / kRosetteRays;  // in scans since the first
  const double a1 = 2 * kPi * kRosettePrism1 * t, a2 = 2 * kPi * kRosettePrism2 * t;
  const double u = 0.5 * (std::cos(a1) + std::cos(a2)), v = 0.5 * (std::sin(a1) + std::sin(a2));
  const double az = u * 0.5 * kRosetteAzimuthDeg * kPi / 180, el = v * 0.5 * kRosetteElevationDeg * kPi / 180;
  return {Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)), az,
          double(k) / kRosetteRays, 0, k};
}

SensorModel sensorModel(SyntheticSensor s) {
  switch (s) {
    case SyntheticSensor::Rosette:
      return {1, kRosetteRays, 0.0, 0.0, kRosetteRange, false};
    case SyntheticSensor::Vlp16:
      return {16, 1800, 15.0, 30.0, 100.0, false};
    case SyntheticSensor::Os128:
      return {128, 1024, 22.5, 45.0, 120.0, true};
    case SyntheticSensor::Hdl64:
      break;
  }
  return {64, 2083, 2.0, 26.9, 120.0, false};  // 360 / 0.1728 azimuths
}
constexpr int kBins = 360;  // azimuth bins for culling

struct Ray {
  Eigen::Vector3d o, d;  // origin, unit direction
};

// A solid that a ray can hit: oriented box (yaw), vertical cylinder or sphere.
struct Solid {
  enum Kind { Box, Cylinder, Sphere } kind;
  Eigen::Vector3d c;  // centre (cylinder: base centre)
  Eigen::Vector3d h;  // box half extents; cylinder: (radius, -, height); sphere: (radius, -, -)
  double yaw = 0;
  double footprint() const { return kind == Box ? std::hypot(h.x(), h.y()) : h.x(); }

  // Distance along the ray to the first hit, or +inf.
  double hit(const Ray& r) const {
    const double inf = std::numeric_limits<double>::infinity();
    if (kind == Sphere) {
      const Eigen::Vector3d oc = r.o - c;
      const double b = oc.dot(r.d), q = oc.squaredNorm() - h.x() * h.x(), disc = b * b - q;
      if (disc < 0) return inf;
      const double t = -b - std::sqrt(disc);
      return t > 0 ? t : inf;
    }
    if (kind == Cylinder) {
      const double ox = r.o.x() - c.x(), oy = r.o.y() - c.y();
      const double a = r.d.x() * r.d.x() + r.d.y() * r.d.y(), b = ox * r.d.x() + oy * r.d.y();
      const double q = ox * ox + oy * oy - h.x() * h.x(), disc = b * b - a * q;
      if (a < 1e-12 || disc < 0) return inf;
      const double t = (-b - std::sqrt(disc)) / a, z = r.o.z() + t * r.d.z();
      return (t > 0 && z >= c.z() && z <= c.z() + h.z()) ? t : inf;
    }
    // Box: the ray in the box's frame, then the slab test.
    const double cs = std::cos(-yaw), sn = std::sin(-yaw);
    const Eigen::Vector3d p = r.o - c;
    const Eigen::Vector3d o(cs * p.x() - sn * p.y(), sn * p.x() + cs * p.y(), p.z());
    const Eigen::Vector3d d(cs * r.d.x() - sn * r.d.y(), sn * r.d.x() + cs * r.d.y(), r.d.z());
    double t0 = 0, t1 = inf;
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(d[a]) < 1e-12) {
        if (std::fabs(o[a]) > h[a]) return inf;
        continue;
      }
      double ta = (-h[a] - o[a]) / d[a], tb = (h[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) return inf;
    }
    return t0 > 0 ? t0 : inf;
  }
};

// The road's centre line: straights and arcs, as (x, y, heading) by arc length.
struct Path {
  struct Piece {
    double length, curvature;
  };
  std::vector<Piece> pieces;
  void at(double s, double& x, double& y, double& heading) const {
    x = y = heading = 0;
    for (const auto& p : pieces) {
      const double l = std::min(s, p.length);
      if (std::fabs(p.curvature) < 1e-9) {
        x += l * std::cos(heading);
        y += l * std::sin(heading);
      } else {
        const double h1 = heading + l * p.curvature;
        x += (std::sin(h1) - std::sin(heading)) / p.curvature;
        y -= (std::cos(h1) - std::cos(heading)) / p.curvature;
        heading = h1;
      }
      s -= l;
      if (s <= 0) return;
    }
    x += s * std::cos(heading);  // beyond the end: straight on
    y += s * std::sin(heading);
  }
};

struct World {
  Path path;
  std::vector<Solid> solids;
  double slope_x = 0.01, slope_y = -0.005;  // ground z = slope_x x + slope_y y
  double ground(double x, double y) const { return slope_x * x + slope_y * y; }
};

// Two bare walls and a ceiling along a straight path, a 3.2 m x 3 m section.
World buildCorridor(double length) {
  World w;
  w.slope_x = w.slope_y = 0;  // level: the walls stand on the floor all along
  w.path.pieces = {{1e4, 0}};
  const double half = 0.5 * (length + 400);
  for (double side : {-1.0, 1.0})
    w.solids.push_back(
        {Solid::Box, {half - 100, side * 1.7, w.ground(half - 100, side * 1.7) + 1.5}, {half, 0.1, 1.5}});
  w.solids.push_back({Solid::Box, {half - 100, 0, w.ground(half - 100, 0) + 3.1}, {half, 1.8, 0.1}});
  return w;
}

World buildWorld(std::uint64_t seed, double length, SyntheticScene scene) {
  if (scene == SyntheticScene::Corridor) return buildCorridor(length);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  World w;
  // Straight, a right turn, straight, a gentle left, straight.
  w.path.pieces = {{40 + 30 * u(rng), 0}, {35, -1.0 / 22}, {30 + 20 * u(rng), 0}, {60, 1.0 / 60}, {1e4, 0}};
  auto place = [&](double s, double lateral, double z_above, Solid solid) {
    double x, y, h;
    w.path.at(s, x, y, h);
    solid.c = Eigen::Vector3d(x - lateral * std::sin(h), y + lateral * std::cos(h), 0);
    solid.c.z() = w.ground(solid.c.x(), solid.c.y()) + z_above;
    solid.yaw += h;
    w.solids.push_back(solid);
  };
  for (double side : {-1.0, 1.0}) {
    for (double s = -60; s < length + 140;) {  // facades with recesses and gaps
      const double len = 6 + 12 * u(rng), depth = 9 + 3 * u(rng), height = 5 + 15 * u(rng);
      if (u(rng) > 0.15) place(s + len / 2, side * (depth + 3), height / 2, {Solid::Box, {}, {len / 2, 3, height / 2}});
      s += len + (u(rng) < 0.3 ? 2 + 6 * u(rng) : 0.3);
    }
    for (double s = -60; s < length + 140; s += 5)  // curbs
      place(s + 2.5, side * 4.2, 0.075, {Solid::Box, {}, {2.5, 0.15, 0.075}});
    for (double s = -50 + 10 * u(rng); s < length + 130; s += 15 + 15 * u(rng))  // poles
      place(s, side * 5.0, 0, {Solid::Cylinder, {}, {0.12, 0, 6 + 2 * u(rng)}});
    for (double s = -50 + 8 * u(rng); s < length + 130; s += 6 + 20 * u(rng))  // parked cars
      if (u(rng) < 0.7) place(s, side * 3.0, 0.75, {Solid::Box, {}, {2.1, 0.9, 0.75}, 0.05 * (u(rng) - 0.5)});
    for (double s = -50 + 12 * u(rng); s < length + 130; s += 12 + 18 * u(rng)) {  // trees
      place(s, side * 6.5, 0, {Solid::Cylinder, {}, {0.2, 0, 2.8}});
      place(s, side * 6.5, 3.6 + u(rng), {Solid::Sphere, {}, {1.3 + 0.6 * u(rng), 0, 0}});
    }
    for (double s = -40 + 30 * u(rng); s < length + 120; s += 40 + 40 * u(rng))  // low walls
      place(s, side * 7.5, 0.6, {Solid::Box, {}, {4 + 4 * u(rng), 0.15, 0.6}});
  }
  return w;
}

// Speed varies smoothly between 0.5 and 1.2 m per frame.
double arcLengthAt(std::size_t frame, double phase) {
  double s = 0;
  for (std::size_t i = 0; i < frame; ++i) s += 0.85 + 0.35 * std::sin(0.07 * double(i) + phase);
  return s;
}

Pose sensorPose(const World& w, double s, double heading_offset) {
  double x, y, h;
  w.path.at(s, x, y, h);
  h += heading_offset;
  const double z = w.ground(x, y) + kSensorHeight;
  // Level with the sloped ground: pitch and roll from the plane's gradient.
  const Eigen::Vector3d up = Eigen::Vector3d(-w.slope_x, -w.slope_y, 1).normalized();
  const Eigen::Vector3d fwd0(std::cos(h), std::sin(h), 0);
  const Eigen::Vector3d fwd = (fwd0 - fwd0.dot(up) * up).normalized(), left = up.cross(fwd);
  Pose P = Pose::Identity();
  P.block<3, 1>(0, 0) = fwd;
  P.block<3, 1>(0, 1) = left;
  P.block<3, 1>(0, 2) = up;
  P.block<3, 1>(0, 3) = Eigen::Vector3d(x, y, z);
  return P;
}

void mkdirs(const std::string& path) {
  std::string p;
  for (std::size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (!p.empty() && ::mkdir(p.c_str(), 0755) != 0 && errno != EEXIST)
        throw IoError(p + ": cannot create directory");
    }
    if (i < path.size()) p += path[i];
  }
}

}  // namespace

SyntheticSensor syntheticSensor(const std::string& name) {
  if (name == "hdl64") return SyntheticSensor::Hdl64;
  if (name == "vlp16") return SyntheticSensor::Vlp16;
  if (name == "os128") return SyntheticSensor::Os128;
  if (name == "rosette") return SyntheticSensor::Rosette;
  throw std::invalid_argument("fpps: unknown synthetic sensor '" + name + "' (hdl64, vlp16, os128, rosette)");
}

SyntheticScene syntheticScene(const std::string& name) {
  if (name == "street") return SyntheticScene::Street;
  if (name == "corridor") return SyntheticScene::Corridor;
  throw std::invalid_argument("fpps: unknown synthetic scene '" + name + "' (street, corridor)");
}

Eigen::Matrix4d syntheticVeloToCam() {
  Eigen::Matrix4d Tr = Eigen::Matrix4d::Identity();
  Tr.topLeftCorner<3, 3>() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  Tr.topRightCorner<3, 1>() << 0.0, -0.08, -0.27;
  return Tr;
}

SyntheticSequence simulateLidarSequence(const SyntheticLidarOptions& o) {
  if (o.frames == 0) throw std::invalid_argument("fpps: a synthetic sequence needs at least one frame");
  std::mt19937_64 rng(o.seed * 0x9e3779b97f4a7c15ULL + 1);
  std::uniform_real_distribution<double> u(0, 1);
  const double phase = 6.28 * u(rng);
  const double length = arcLengthAt(o.frames, phase);
  const World world = buildWorld(o.seed, length, o.scene);
  const SensorModel m = sensorModel(o.sensor);
  std::normal_distribution<double> noise(0.0, o.range_noise);
  SyntheticSequence out;
  Trajectory poses;
  for (std::size_t f = 0; f < o.frames; ++f) {
    const double swing = (f % 2 ? 1.0 : -1.0) * o.heading_swing_deg * kPi / 180;
    poses.push_back(sensorPose(world, arcLengthAt(f, phase), swing));
  }
  for (std::size_t f = 0; f < o.frames; ++f) {
    const Pose& P = poses[f];
    out.velodyne_poses.push_back(poses[0].inverse() * P);
    const Eigen::Matrix3d R = P.topLeftCorner<3, 3>();
    const Eigen::Vector3d origin = P.topRightCorner<3, 1>();
    // The motion over this sweep, as odometry's frame motions (previous frame to this one).
    const Pose sweep = !o.moving_sweep || o.frames < 2 ? Pose::Identity()
                       : f > 0                         ? Pose(poses[f - 1].inverse() * P)
                                                       : Pose(P.inverse() * poses[1]);
    const Eigen::AngleAxisd turn(Eigen::Matrix3d(sweep.topLeftCorner<3, 3>()));
    const Eigen::Vector3d shift = sweep.topRightCorner<3, 1>();
    // Cull: each solid goes to the azimuth bins (sensor frame) its footprint covers.
    std::vector<std::vector<int>> bins(kBins);
    for (std::size_t i = 0; i < world.solids.size(); ++i) {
      const Eigen::Vector3d rel = R.transpose() * (world.solids[i].c - origin);
      const double dist = std::hypot(rel.x(), rel.y()), r = world.solids[i].footprint() + 0.5 + shift.norm();
      if (dist - r > m.max_range) continue;
      const double mid = std::atan2(rel.y(), rel.x()) * 180 / kPi;
      const double half = dist <= r ? 180 : std::asin(r / dist) * 180 / kPi + 1;
      for (int b = int(std::floor(mid - half));
           b <= int(std::ceil(mid + half)) && b - int(std::floor(mid - half)) < kBins; ++b)
        bins[std::size_t(((b % kBins) + kBins) % kBins)].push_back(int(i));
    }
    PointCloud scan;
    std::vector<float> times;
    const std::size_t reflectance_start = out.reflectance.size();
    if (m.organized) {
      scan.resize(std::size_t(m.beams) * std::size_t(m.azimuths));  // (0, 0, 0): no return
      out.reflectance.resize(reflectance_start + scan.size(), 0.0f);
      times.resize(scan.size(), 0.0f);
    }
    // Capture time in the sweep, 0 to 1, clockwise from its start; where the
    // sensor is then: the fraction (t - 0.5) of the sweep's motion (deskew's model).
    auto cast = [&](const RayDirection& r) {
      const double az = r.azimuth < 0 ? r.azimuth + 2 * kPi : r.azimuth;
      const auto& candidates = bins[std::size_t(int(az * 180 / kPi) % kBins)];
      const Eigen::Matrix3d R_at =
          R * Eigen::AngleAxisd((r.capture - 0.5) * turn.angle(), turn.axis()).toRotationMatrix();
      const Eigen::Vector3d origin_at = origin + R * ((r.capture - 0.5) * shift);
      const Ray ray = o.moving_sweep ? Ray{origin_at, R_at * r.local} : Ray{origin, R * r.local};
      // Ground plane z = sx x + sy y.
      double t = std::numeric_limits<double>::infinity();
      const double denom = ray.d.z() - world.slope_x * ray.d.x() - world.slope_y * ray.d.y();
      if (denom < -1e-9) t = (world.ground(ray.o.x(), ray.o.y()) - ray.o.z()) / denom;
      for (int i : candidates) t = std::min(t, world.solids[std::size_t(i)].hit(ray));
      const double dropped = u(rng), jitter = noise(rng), refl = 0.15 + 0.5 * u(rng);
      if (!(t < m.max_range) || dropped < o.dropout) return;
      const Eigen::Vector3f p = (r.local * (t + jitter)).cast<float>();
      if (m.organized) {
        const std::size_t at = std::size_t(r.row) * std::size_t(m.azimuths) + std::size_t(r.column);
        std::copy_n(p.data(), 3, scan.data() + 4 * at);
        out.reflectance[reflectance_start + at] = float(refl);
        times[at] = float(0.1 * r.capture);
      } else {
        scan.push_back(p);
        out.reflectance.push_back(float(refl));
        times.push_back(float(0.1 * r.capture));
      }
    };
    if (o.sensor == SyntheticSensor::Rosette)
      for (int k = 0; k < kRosetteRays; ++k) cast(rosetteRay(f, k));
    else
      for (int a = 0; a < m.azimuths; ++a) {
        const double az = 2 * kPi * a / m.azimuths, ca = std::cos(az), sa = std::sin(az);
        const double start = o.sweep_start_deg * kPi / 180;
        const double capture = std::fmod(std::fmod(start - az, 2 * kPi) + 2 * kPi, 2 * kPi) / (2 * kPi);
        for (int b = 0; b < m.beams; ++b) {
          const double el = (m.top_deg - m.span_deg * b / (m.beams - 1)) * kPi / 180;
          cast({Eigen::Vector3d(std::cos(el) * ca, std::cos(el) * sa, std::sin(el)), az, capture, b, a});
        }
      }
    out.scans.push_back(std::move(scan));
    out.times.push_back(std::move(times));
  }
  return out;
}

std::string writeSyntheticKitti(const std::string& root, const std::string& sequence, const SyntheticLidarOptions& o) {
  const SyntheticSequence s = simulateLidarSequence(o);
  const std::string dir = root + "/sequences/" + sequence;
  mkdirs(dir + "/velodyne");
  mkdirs(root + "/poses");
  std::size_t r = 0;
  for (std::size_t f = 0; f < s.scans.size(); ++f) {
    char name[48];         // room for any size_t
    if (o.moving_sweep) {  // the capture times matter: scans as PCD, with a time field
      std::snprintf(name, sizeof name, "/velodyne/%06zu.pcd", f);
      const auto first = s.reflectance.begin() + long(r);
      writeTimedScanPcd(dir + name, s.scans[f], std::vector<float>(first, first + long(s.scans[f].size())), s.times[f]);
      r += s.scans[f].size();
      continue;
    }
    std::snprintf(name, sizeof name, "/velodyne/%06zu.bin", f);
    std::ofstream out(dir + name, std::ios::binary);
    for (std::size_t i = 0; i < s.scans[f].size(); ++i) {
      const float rec[4] = {s.scans[f].data()[4 * i], s.scans[f].data()[4 * i + 1], s.scans[f].data()[4 * i + 2],
                            s.reflectance[r++]};
      out.write(reinterpret_cast<const char*>(rec), sizeof rec);
    }
    if (!out) throw IoError(dir + name + ": write failed");
  }
  const Eigen::Matrix4d Tr = syntheticVeloToCam();
  std::ofstream calib(dir + "/calib.txt"), times(dir + "/times.txt");
  calib << "Tr:" << std::scientific;
  for (int k = 0; k < 12; ++k) calib << " " << Tr(k / 4, k % 4);
  calib << "\n";
  Trajectory cam;
  for (std::size_t f = 0; f < s.velodyne_poses.size(); ++f) {
    times << std::scientific << 0.1 * double(f) << "\n";
    cam.push_back(Tr * s.velodyne_poses[f] * Tr.inverse());
  }
  if (!calib || !times) throw IoError(dir + ": cannot write calib.txt or times.txt");
  writeKittiPoses(root + "/poses/" + sequence + ".txt", cam);
  return dir;
}

}  // namespace fpps
