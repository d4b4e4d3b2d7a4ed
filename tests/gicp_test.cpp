// Generalized-ICP: its covariances, its system, its accuracy, and the same
// bits on every backend and thread count.
#include "fpps/gicp.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cstring>

#include "fpps/icp.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

const Eigen::Matrix4f kMotion = rigidMotion(0.04, -0.01, 0.02, {0.35, -0.2, 0.05});  // target <- source

struct Pair {
  PointCloud source, target;
};
// A street: the target scene, and another draw of its points (noisy, sampled
// apart from the target's) seen from the source's frame.
Pair streetPair(std::size_t source_points = 6000) {
  Pair p{transformed(sampleStreetScene(source_points, 3, 9), kMotion.inverse()), sampleStreetScene(60000, 3, 4)};
  return p;
}

IterativeClosestPoint gicp(const std::string& backend) {
  IterativeClosestPoint icp = test::paperIcp(backend, Method::Gicp);
  icp.setTransformationEpsilon(1e-10);
  return icp;
}

double translationError(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) {
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}
double rotationErrorDeg(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) {
  const Eigen::Matrix3d d = (a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>()).cast<double>();
  return Eigen::AngleAxisd(d).angle() * 180 / M_PI;
}

TEST(Gicp, CovariancesArePlanesRegularisedAsSegalEtAl) {
  const float plane[4] = {0, 0.6f, 0.8f, 1};
  const Eigen::Matrix3d C = gicpCovariance(plane, 1e-3);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  EXPECT_NEAR(eig.eigenvalues()(0), 1e-3, 1e-6);  // the float normal is unit to 1e-7
  EXPECT_NEAR(eig.eigenvalues()(1), 1, 1e-6);
  EXPECT_NEAR(eig.eigenvalues()(2), 1, 1e-6);
  EXPECT_NEAR(std::abs(eig.eigenvectors().col(0).dot(Eigen::Vector3d(0, 0.6, 0.8))), 1, 1e-6);
  const float none[4] = {0, 0, 0, 0};
  EXPECT_EQ(gicpCovariance(none, 1e-3), Eigen::Matrix3d::Identity());
}

TEST(Gicp, PlanesComeFromTheKNearestPoints) {
  PointCloud c;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) c.push_back(0.1f * i, 0.1f * j, 0.02f * i);  // a tilted plane
  c.push_back(50, 50, 50);  // far from all: its 20 nearest are the plane's, so it gets a plane too
  GicpOptions o;
  const Normals n = gicpPlanes(c, o);
  const Eigen::Vector3f expected = Eigen::Vector3f(-0.02f, 0, 0.1f).normalized();
  for (std::size_t i = 0; i + 1 < c.size(); ++i) {
    ASSERT_EQ(n.nxyz[4 * i + 3], 1.0f) << i;
    EXPECT_NEAR(std::abs(Eigen::Vector3f(n.nxyz.data() + 4 * i).dot(expected)), 1.0f, 1e-4f) << i;
  }
  o.neighbors = 2;
  IterativeClosestPoint icp("cpu");
  EXPECT_THROW(icp.setGicpOptions(o), std::invalid_argument);
  o = GicpOptions();
  o.epsilon = 0;
  EXPECT_THROW(icp.setGicpOptions(o), std::invalid_argument);
  o = GicpOptions();
  o.optimizer_iterations = 0;
  EXPECT_THROW(icp.setGicpOptions(o), std::invalid_argument);
}

// A single correspondence's terms are the textbook ones: H = J^T M J and
// b = J^T M d, M = (C_t + R C_s R^T)^-1.
TEST(Gicp, OneCorrespondencesTermsAreJtMJAndJtMd) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const float s[3] = {1.5f, -2.0f, 0.5f}, t[3] = {1.6f, -1.9f, 0.45f};
  const float ns[4] = {0, 0, 1, 1}, nt[4] = {0.6f, 0, 0.8f, 1};
  const GicpScales k = GicpScales::choose(10, 1, 1, 1e-3);
  GicpSums sums{};
  addGicp(sums, k, R, s, t, ns, nt, 1e-3);
  const GicpSystem g = toGicpSystem(sums, k);
  const Eigen::Matrix3d M = (gicpCovariance(nt, 1e-3) + R * gicpCovariance(ns, 1e-3) * R.transpose()).inverse();
  const Eigen::Vector3d p(s[0], s[1], s[2]), d = Eigen::Vector3f(t[0] - s[0], t[1] - s[1], t[2] - s[2]).cast<double>();
  Eigen::Matrix<double, 3, 6> J;
  J << 0, p.z(), -p.y(), 1, 0, 0, -p.z(), 0, p.x(), 0, 1, 0, p.y(), -p.x(), 0, 0, 0, 1;
  EXPECT_EQ(g.count, 1u);
  EXPECT_LT((g.H - J.transpose() * M * J).norm(), 1e-9 * (J.transpose() * M * J).norm());
  EXPECT_LT((g.b - J.transpose() * M * d).norm(), 1e-9 * (J.transpose() * M * d).norm());
  EXPECT_NEAR(g.sum_weighted, d.dot(M * d), 1e-9 * d.dot(M * d));
  EXPECT_NEAR(g.sum_squared_distance, d.squaredNorm(), 1e-9);
  const Eigen::Matrix<double, 6, 1> gradient = J.transpose() * M * d;
  EXPECT_LT((g.gradient_spread - gradient * gradient.transpose()).norm(), 1e-9 * gradient.squaredNorm());
}

TEST(Gicp, RecoversAStreetsMotionWithinMillimetres) {
  const Pair p = streetPair();
  IterativeClosestPoint icp = gicp("cpu");
  icp.setInputSource(p.source);
  icp.setInputTarget(p.target);
  const Eigen::Matrix4f T = icp.align();
  std::cout << "[gicp] street: " << icp.getIterations() << " iterations, |dt| " << translationError(T, kMotion)
            << " m, rotation " << rotationErrorDeg(T, kMotion) << " deg\n";
  EXPECT_TRUE(icp.hasConverged()) << toString(icp.getStopReason());
  EXPECT_LT(translationError(T, kMotion), 5e-3);
  EXPECT_LT(rotationErrorDeg(T, kMotion), 0.05);
  EXPECT_TRUE(std::isfinite(icp.getConditioning().ratio));
  EXPECT_TRUE(icp.getCovariance().valid);
}

// More Gauss-Newton steps on each search's correspondences (PCL's inner
// optimiser) go to the same minimum in no more searches.
TEST(Gicp, OptimizerStepsPerSearchReachTheSameSolutionInFewerSearches) {
  const Pair p = streetPair();
  auto run = [&](int steps) {
    IterativeClosestPoint icp = gicp("cpu");
    GicpOptions o;
    o.optimizer_iterations = steps;
    icp.setGicpOptions(o);
    icp.setInputSource(p.source);
    icp.setInputTarget(p.target);
    const Eigen::Matrix4f T = icp.align();
    return std::make_pair(T, icp.getIterations());
  };
  const auto one = run(1), many = run(10);
  std::cout << "[gicp] searches: " << one.second << " with one step each, " << many.second << " with up to 10\n";
  EXPECT_LE(many.second, one.second);
  EXPECT_LT(translationError(one.first, many.first), 1e-3);
  EXPECT_LT(rotationErrorDeg(one.first, many.first), 0.01);
}

TEST(Gicp, EveryBackendAndThreadCountGivesTheSameBits) {
  const Pair p = streetPair(4096);
  auto run = [&](const std::string& backend, int threads) {
    BackendOptions options;
    options.threads = threads;
    IterativeClosestPoint icp(backend, options);
    icp.setSettings(IcpSettings());
    icp.setMethod(Method::Gicp);
    NormalOptions n;
    n.threads = threads;
    icp.setNormalOptions(n);
    icp.setInputSource(p.source);
    icp.setInputTarget(p.target);
    const Eigen::Matrix4f T = icp.align();
    return std::make_pair(T, icp.getIterations());
  };
  const auto reference = run("cpu", 1);
  EXPECT_GT(reference.second, 1);
  for (const std::string& backend : test::runnableBackends())
    for (int threads : {1, 2}) {
      const auto r = run(backend, threads);
      EXPECT_EQ(std::memcmp(r.first.data(), reference.first.data(), sizeof(float) * 16), 0)
          << backend << " with " << threads << " threads:\n"
          << r.first << "\nagainst\n"
          << reference.first;
      EXPECT_EQ(r.second, reference.second) << backend;
    }
}

TEST(Gicp, AKeptTargetKeepsItsCovariancesAndANewSourceGetsItsOwn) {
  const Pair p = streetPair(4096);
  IterativeClosestPoint icp = gicp("cpu");
  icp.setInputTarget(p.target);
  icp.setInputSource(p.source);
  icp.align();
  const PointCloud moved = transformed(p.source, rigidMotion(0, 0, 0, {0, 0.1, 0}));  // 10 cm across the street
  icp.setInputSource(moved);
  const Eigen::Matrix4f kept = icp.align();
  IterativeClosestPoint fresh = gicp("cpu");
  fresh.setInputTarget(p.target);
  fresh.setInputSource(moved);
  const Eigen::Matrix4f anew = fresh.align();
  EXPECT_EQ(std::memcmp(kept.data(), anew.data(), sizeof(float) * 16), 0) << kept << "\nagainst\n" << anew;
  EXPECT_LT(translationError(kept, kMotion * rigidMotion(0, 0, 0, {0, -0.1, 0})), 1e-2);
}

// One ICP, its target kept, the method switched between aligns (point-to-point,
// GICP, point-to-plane, point-to-point, point-to-plane): each answer the same
// bits as a fresh ICP's for that method, on every engine, opencl's fused
// point-to-plane pass among them. A cost's state left behind by another (a
// grid, normals, covariances) would move an answer.
TEST(Gicp, SwitchingTheMethodOnAKeptTargetGivesAFreshIcpsAnswers) {
  const Pair p = streetPair(3000);
  struct Engine {
    std::string backend, fused_plane;
  };
  std::vector<Engine> engines;
  for (const std::string& b : test::runnableBackends()) {
    engines.push_back({b, ""});
    if (b == "opencl") engines.push_back({b, "on"});
  }
  for (const Engine& e : engines) {
    BackendOptions options;
    options.fused_plane = e.fused_plane;
    auto configured = [&](Method m) {
      IterativeClosestPoint icp = test::paperIcp(e.backend, m, options);
      icp.setTransformationEpsilon(1e-10);
      return icp;
    };
    IterativeClosestPoint kept = configured(Method::PointToPoint);
    kept.setInputTarget(p.target);
    kept.setInputSource(p.source);
    for (Method m : {Method::PointToPoint, Method::Gicp, Method::PointToPlane, Method::PointToPoint,
                     Method::PointToPlane}) {
      kept.setMethod(m);
      const Eigen::Matrix4f switched = kept.align();
      IterativeClosestPoint fresh = configured(m);
      fresh.setInputTarget(p.target);
      fresh.setInputSource(p.source);
      const Eigen::Matrix4f anew = fresh.align();
      EXPECT_EQ(std::memcmp(switched.data(), anew.data(), sizeof(float) * 16), 0)
          << e.backend << (e.fused_plane.empty() ? "" : " fused") << ", " << methodName(m) << ":\n"
          << switched << "\nagainst a fresh ICP's\n"
          << anew;
      EXPECT_EQ(kept.getIterations(), fresh.getIterations()) << e.backend << ", " << methodName(m);
      EXPECT_LT(translationError(switched, kMotion), 0.05) << e.backend << ", " << methodName(m);
    }
  }
}

TEST(Gicp, TooFewCorrespondencesStopWithThatReason) {
  IterativeClosestPoint icp = gicp("cpu");
  icp.setInputTarget(test::randomCloud(100, 1, 1));
  icp.setInputSource(transformed(test::randomCloud(100, 1, 2), rigidMotion(0, 0, 0, {50, 0, 0})));
  icp.align();
  EXPECT_EQ(icp.getStopReason(), StopReason::NotEnoughCorrespondences);
  EXPECT_FALSE(icp.hasConverged());
}

}  // namespace
}  // namespace fpps
