#include "fpps/synthetic.h"

#include <Eigen/Geometry>
#include <random>
#include <vector>

namespace fpps {
namespace {

// An axis-aligned rectangle: origin + u * [0,1] * edge_u + v * [0,1] * edge_v.
struct Patch {
  Eigen::Vector3f origin, edge_u, edge_v;
  float area() const { return edge_u.cross(edge_v).norm(); }
};

void addBox(std::vector<Patch>& s, const Eigen::Vector3f& lo, const Eigen::Vector3f& size) {
  const Eigen::Vector3f x(size.x(), 0, 0), y(0, size.y(), 0), z(0, 0, size.z());
  s.push_back({lo, x, y});
  s.push_back({lo + z, x, y});
  s.push_back({lo, x, z});
  s.push_back({lo + y, x, z});
  s.push_back({lo, y, z});
  s.push_back({lo + x, y, z});
}

std::vector<Patch> buildScene(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Patch> s;
  s.push_back({{-25, -8, 0}, {50, 0, 0}, {0, 16, 0}});  // road and pavements
  for (float side : {-1.0f, 1.0f}) {
    s.push_back({{-25, side * 5.0f, 0}, {50, 0, 0}, {0, 0, 0.15f}});  // curbs
    // Facades: segments of varying depth with recesses between them.
    for (float x = -25; x < 25;) {
      const float len = 4 + 8 * u(rng), depth = side * (8 + 1.5f * u(rng)), h = 6 + 10 * u(rng);
      s.push_back({{x, depth, 0}, {len, 0, 0}, {0, 0, h}});
      s.push_back({{x, depth, 0}, {0, side * 1.5f, 0}, {0, 0, h}});
      x += len;
    }
    for (int i = 0; i < 4; ++i)
      addBox(s, {-22 + 12 * float(i) + 4 * u(rng), side * 3.2f - 0.9f, 0}, {4.2f, 1.8f, 1.5f});
    for (int i = 0; i < 5; ++i) addBox(s, {-24 + 10 * float(i) + 3 * u(rng), side * 5.6f, 0}, {0.2f, 0.2f, 5.0f});
  }
  return s;
}

}  // namespace

PointCloud sampleStreetScene(std::size_t n, std::uint64_t scene_seed, std::uint64_t sample_seed, float noise) {
  const std::vector<Patch> scene = buildScene(scene_seed);
  std::vector<float> areas;
  for (const auto& p : scene) areas.push_back(p.area());
  std::mt19937_64 rng(sample_seed);
  std::discrete_distribution<std::size_t> pick(areas.begin(), areas.end());
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> jitter(0.0f, noise);
  PointCloud cloud;
  cloud.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Patch& p = scene[pick(rng)];
    Eigen::Vector3f q = p.origin + u(rng) * p.edge_u + u(rng) * p.edge_v;
    if (noise > 0) q += Eigen::Vector3f(jitter(rng), jitter(rng), jitter(rng));
    cloud.push_back(q);
  }
  return cloud;
}

Eigen::Matrix4f rigidMotion(double yaw, double pitch, double roll, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T.cast<float>();
}

}  // namespace fpps
