// What an estimate is worth: the covariance each align predicts against the
// spread of the estimates over 200 noise draws of a scene whose noise is
// known, for each cost; in a corridor, the weakest direction is its axis;
// and every backend predicts the same, bit for bit.
#include "fpps/covariance.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "fpps/icp.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

constexpr double kNoise = 0.01;  // m, 1 sigma per axis
constexpr int kDraws = 200;

// Sparse points in a box (1.1 m apart on average): a noisy point's nearest
// neighbour is its own, so point-to-point's residuals are the noise. The box
// lies off the origin, where rotation and translation are correlated.
PointCloud scatteredBox() {
  std::mt19937 draw(1);
  std::uniform_real_distribution<float> x(0, 20), z(-2, 3);
  PointCloud c;
  for (int i = 0; i < 1500; ++i) c.push_back(x(draw), x(draw), z(draw));
  return c;
}

// A room of dense planes (0.2 m apart) in six orientations, and where a
// source point may lie on them: away from every edge, where the normals are the planes'.
struct Plane {
  Eigen::Vector3d origin, u, v;  // points origin + a u + b v, a and b in [0, 1]
};
const std::vector<Plane>& room() {
  static const std::vector<Plane> planes = {
      {{-10, -10, 0}, {20, 0, 0}, {0, 20, 0}},  // floor
      {{12, -10, 0}, {0, 20, 0}, {0, 0, 4}},    // walls
      {{-10, 12, 0}, {20, 0, 0}, {0, 0, 4}},   {{-12, -10, 0}, {0, 8, 0}, {0, 0, 4}},
      {{-4, -4, 0}, {3, 3, 0}, {0, 0, 3}},  // a pillar's face, at 45 degrees
      {{2, -6, 3}, {4, 0, 1}, {0, 4, 0}},   // a ramp
  };
  return planes;
}
Eigen::Vector3d on(const Plane& p, double a, double b) {
  return p.origin + a * p.u + b * p.v;
}
PointCloud denseRoom() {
  PointCloud c;
  for (const Plane& p : room()) {
    const int na = int(p.u.norm() / 0.2), nb = int(p.v.norm() / 0.2);
    for (int i = 0; i <= na; ++i)
      for (int j = 0; j <= nb; ++j) c.push_back(on(p, double(i) / na, double(j) / nb).cast<float>());
  }
  return c;
}
std::vector<Eigen::Vector3d> roomSamples(std::mt19937& draw, int per_plane) {
  std::vector<Eigen::Vector3d> out;
  for (const Plane& p : room()) {
    const double ma = 1.0 / p.u.norm(), mb = 1.0 / p.v.norm();  // 1 m from the edges
    std::uniform_real_distribution<double> a(ma, 1 - ma), b(mb, 1 - mb);
    for (int k = 0; k < per_plane; ++k) out.push_back(on(p, a(draw), b(draw)));
  }
  return out;
}

const Eigen::Matrix4d kTruth = rigidMotion(0.05, 0.02, -0.03, {0.8, -0.4, 0.1}).cast<double>();  // target <- source

// The left error d of an estimate (T = exp(d) truth): rotation, translation.
Eigen::Matrix<double, 6, 1> leftError(const Eigen::Matrix4d& estimate) {
  const Eigen::Matrix4d E = estimate * kTruth.inverse();
  const Eigen::AngleAxisd r(Eigen::Matrix3d(E.topLeftCorner<3, 3>()));
  Eigen::Matrix<double, 6, 1> d;
  d << r.angle() * r.axis(), E.topRightCorner<3, 1>();
  return d;
}

// threads 0: all cores. One keeps the 200-draw tests fast beside other
// processes (ctest -j): OpenMP's spinning threads would share cores.
IterativeClosestPoint converging(const std::string& backend, Method method, int threads = 0) {
  BackendOptions options;
  options.threads = threads;
  IterativeClosestPoint icp(backend, options);  // the host's sums and normals take the same threads
  icp.setMethod(method);
  icp.setMaxCorrespondenceDistance(0.5);
  icp.setMaximumIterations(100);
  icp.setTransformationEpsilon(1e-14);  // run to the noise's optimum, not 3 mm short of it
  return icp;
}

// A source: the points, noisy, in the source's frame.
PointCloud noisySource(const std::vector<Eigen::Vector3d>& points, std::mt19937& draw) {
  std::normal_distribution<double> noise(0, kNoise);
  const Eigen::Matrix4d to_source = kTruth.inverse();
  PointCloud c;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d q = p + Eigen::Vector3d(noise(draw), noise(draw), noise(draw));
    c.push_back((to_source.topLeftCorner<3, 3>() * q + to_source.topRightCorner<3, 1>()).cast<float>());
  }
  return c;
}

// Predicted against empirical standard deviation of each of the six
// parameters over the draws: within 30 %; and their correlations within 0.15.
void expectPredictedSpread(Method method, const PointCloud& target,
                           const std::function<std::vector<Eigen::Vector3d>(std::mt19937&)>& scene) {
  IterativeClosestPoint icp = converging("cpu", method, 1);
  icp.setInputTarget(target);
  std::mt19937 draw(7);
  std::vector<Eigen::Matrix<double, 6, 1>> errors;
  Eigen::Matrix<double, 6, 1> predicted = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> predicted_matrix = Eigen::Matrix<double, 6, 6>::Zero();
  for (int k = 0; k < kDraws; ++k) {
    icp.setInputSource(noisySource(scene(draw), draw));
    const Eigen::Matrix4f start = (rigidMotion(0.005, 0, 0, {0.05, 0.03, 0}).cast<double>() * kTruth).cast<float>();
    const Eigen::Matrix4d estimate = icp.align(*std::make_unique<PointCloud>(), start).cast<double>();
    ASSERT_TRUE(icp.hasConverged()) << toString(icp.getStopReason());
    const EstimateCovariance c = icp.getCovariance();
    ASSERT_TRUE(c.valid);
    predicted += c.matrix.diagonal().cwiseSqrt() / kDraws;
    predicted_matrix += c.matrix / kDraws;
    errors.push_back(leftError(estimate));
  }
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& e : errors) mean += e / kDraws;
  Eigen::Matrix<double, 6, 6> empirical = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& e : errors) empirical += (e - mean) * (e - mean).transpose() / (kDraws - 1);
  const Eigen::Matrix<double, 6, 1> spread = empirical.diagonal().cwiseSqrt();
  auto correlation = [](const Eigen::Matrix<double, 6, 6>& C, int i, int j) {
    return C(i, j) / std::sqrt(C(i, i) * C(j, j));
  };
  double worst = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j) {
      const double d = std::abs(correlation(predicted_matrix, i, j) - correlation(empirical, i, j));
      EXPECT_LT(d, 0.15) << "correlation of " << i << " and " << j << ": predicted "
                         << correlation(predicted_matrix, i, j) << ", empirical " << correlation(empirical, i, j);
      worst = std::max(worst, d);
    }
  std::cout << "[covariance] correlations within " << worst << " of the empirical ones\n";
  for (int i = 0; i < 6; ++i) {
    std::cout << "[covariance] " << methodName(method) << " parameter " << i << ": predicted " << predicted(i)
              << ", empirical " << spread(i) << " (" << spread(i) / predicted(i) << ")\n";
    EXPECT_GT(spread(i) / predicted(i), 0.7) << i;
    EXPECT_LT(spread(i) / predicted(i), 1.3) << i;
  }
}

TEST(Covariance, PointToPointPredictsTheSpreadOfItsEstimates) {
  const PointCloud box = scatteredBox();
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < box.size(); ++i) points.push_back(box.point(i).cast<double>());
  expectPredictedSpread(Method::PointToPoint, box, [&](std::mt19937&) { return points; });
}

TEST(Covariance, PointToPlanePredictsTheSpreadOfItsEstimates) {
  expectPredictedSpread(Method::PointToPlane, denseRoom(), [](std::mt19937& draw) { return roomSamples(draw, 150); });
}

TEST(Covariance, GicpPredictsTheSpreadOfItsEstimates) {
  expectPredictedSpread(Method::Gicp, denseRoom(), [](std::mt19937& draw) { return roomSamples(draw, 400); });
}

// A corridor 60 m long with door frames: point-to-plane fixes its axis from
// the frames' few points only, so that is the weakest translation, over
// twice less certain than across.
TEST(Covariance, ACorridorsWeakestDirectionIsItsAxis) {
  PointCloud corridor;
  for (float x = -30; x <= 30; x += 0.2f)
    for (float a = -1.5f; a <= 1.5f; a += 0.2f) {
      corridor.push_back(x, a, 0);             // floor
      corridor.push_back(x, -1.5f, 1.5f + a);  // walls
      corridor.push_back(x, 1.5f, 1.5f + a);
    }
  for (float x : {-20.0f, 0.0f, 20.0f})  // door frames: faces across the axis
    for (float y = -1.5f; y <= -1.0f; y += 0.1f)
      for (float z = 0; z <= 3; z += 0.2f) corridor.push_back(x, y, z);
  IterativeClosestPoint icp = converging("cpu", Method::PointToPlane);
  icp.setInputTarget(corridor);
  std::mt19937 draw(3);
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < corridor.size(); i += 3) points.push_back(corridor.point(i).cast<double>());
  icp.setInputSource(noisySource(points, draw));
  icp.align(*std::make_unique<PointCloud>(), kTruth.cast<float>());
  const EstimateCovariance c = icp.getCovariance();
  ASSERT_TRUE(c.valid);
  const Eigen::Vector3d axis = c.weakestTranslation(), std_xyz = c.translationStd();
  std::cout << "[covariance] corridor: weakest translation (" << axis.transpose() << "), std "
            << c.weakestTranslationStd() << " m; along x, y, z " << std_xyz.transpose() << "\n";
  EXPECT_GT(std::abs(axis.x()), 0.95);
  EXPECT_GT(std_xyz.x(), 2 * std::max(std_xyz.y(), std_xyz.z()));  // measured 2.5x
}

TEST(Covariance, EveryBackendPredictsTheSameBitForBit) {
  for (Method method : {Method::PointToPoint, Method::PointToPlane, Method::Gicp}) {
    std::mt19937 draw(11);
    const bool planes = method != Method::PointToPoint;
    const PointCloud target = planes ? denseRoom() : scatteredBox();
    std::vector<Eigen::Vector3d> points;
    if (planes) {
      points = roomSamples(draw, 150);
    } else {
      for (std::size_t i = 0; i < target.size(); ++i) points.push_back(target.point(i).cast<double>());
    }
    const PointCloud source = noisySource(points, draw);
    auto covariance = [&](const std::string& backend) {
      IterativeClosestPoint icp = converging(backend, method);
      icp.setInputTarget(target);
      icp.setInputSource(source);
      icp.align(*std::make_unique<PointCloud>(), kTruth.cast<float>());
      return icp.getCovariance().matrix;
    };
    const Eigen::Matrix<double, 6, 6> cpu = covariance("cpu");
    EXPECT_GT(cpu.norm(), 0);
    for (const std::string& backend : test::runnableBackends()) EXPECT_EQ(covariance(backend), cpu) << backend;
  }
}

TEST(Covariance, TooFewResidualsOrAnUnfixedDirectionAreSaid) {
  EXPECT_FALSE(covarianceOf(Eigen::Matrix<double, 6, 6>::Identity(), 1.0, 6).valid);
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Identity();
  H(3, 3) = 0;  // nothing fixes x
  const EstimateCovariance c = covarianceOf(H, 1.0, 100);
  EXPECT_TRUE(c.valid);
  EXPECT_TRUE(std::isinf(c.translationStd().x()));
  EXPECT_TRUE(std::isinf(c.weakestTranslationStd()));
}

}  // namespace
}  // namespace fpps
