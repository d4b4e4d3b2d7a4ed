// Point-to-plane ICP: normals, the linear system, degeneracy, accuracy.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <limits>
#include <optional>
#include <random>

#include "cloud/kernel_math.h"
#include "cloud/target_grid.h"
#include "fpps/evaluation.h"
#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/normals.h"
#include "fpps/odometry.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

// Every backend, and opencl's fused point-to-plane pass beside its host
// sums (a CPU device, PoCL, takes the host's unless told).
std::vector<std::string> planeEngines() {
  std::vector<std::string> out = test::runnableBackends();
  if (std::find(out.begin(), out.end(), "opencl") != out.end()) out.push_back("opencl-fused");
  return out;
}

IterativeClosestPoint planeIcp(const std::string& engine) {
  if (engine != "opencl-fused") return test::paperIcp(engine, Method::PointToPlane);
  BackendOptions o;
  o.fused_plane = "on";
  return test::paperIcp("opencl", Method::PointToPlane, o);
}

TEST(Normals, PlanesSpheresAndDegenerateNeighbourhoods) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) pts.emplace_back(0.05f * i, 0.05f * j, 0.0f);  // a plane z = 0
  for (int i = 0; i < 10; ++i) pts.emplace_back(5.0f + 0.05f * i, 5.0f, 1.0f);  // an isolated line
  NormalOptions o;
  o.radius = 0.2;
  o.viewpoint = {0.7f, 0.7f, 10.0f};
  const Normals n = estimateNormals(PointCloud(pts), o);
  for (int k = 0; k < 900; ++k) {
    EXPECT_NEAR(n.nxyz[4 * k + 2], 1.0f, 1e-4f) << k;  // towards the viewpoint above
    EXPECT_EQ(n.nxyz[4 * k + 3], 1.0f);
  }
  for (int k = 900; k < 910; ++k) EXPECT_EQ(n.nxyz[4 * k + 3], 0.0f) << "a line has no normal";
  EXPECT_EQ(n.valid, 900u);
  // A sphere: normals are radial.
  std::vector<Eigen::Vector3f> sphere;
  for (int i = 0; i < 60; ++i)
    for (int j = 1; j < 30; ++j) {
      const double th = 2 * M_PI * i / 60, ph = M_PI * j / 30;
      sphere.emplace_back(float(std::sin(ph) * std::cos(th)), float(std::sin(ph) * std::sin(th)), float(std::cos(ph)));
    }
  o.radius = 0.25;
  o.viewpoint = {0, 0, 0};
  const Normals s = estimateNormals(PointCloud(sphere), o);
  for (std::size_t k = 0; k < sphere.size(); k += 37)
    EXPECT_NEAR(std::fabs(Eigen::Vector3f(s.nxyz[4 * k], s.nxyz[4 * k + 1], s.nxyz[4 * k + 2]).dot(sphere[k])), 1.0f,
                0.02f);
  EXPECT_THROW(estimateNormals(PointCloud(pts), NormalOptions{0.0}), std::invalid_argument);
}

// k nearest neighbours instead of a radius (small_gicp's normals): a sparse
// plane still gets them where a radius finds too few points, the query
// point counts as one of the k, and on demand they equal the whole cloud's.
TEST(Normals, FromTheKNearestNeighbours) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) pts.emplace_back(0.5f * i, 0.5f * j, 0.01f * float((i * 7 + j * 3) % 5));  // rough
  NormalOptions radius;
  radius.radius = 0.3;  // under the spacing: nobody's neighbour
  radius.viewpoint = {0, 0, 10};
  EXPECT_EQ(estimateNormals(PointCloud(pts), radius).valid, 0u);
  NormalOptions knn = radius;
  knn.neighbors = 20;
  const Normals n = estimateNormals(PointCloud(pts), knn);
  EXPECT_EQ(n.valid, pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) EXPECT_GT(n.nxyz[4 * k + 2], 0.99f) << k;  // up, to the viewpoint
  knn.neighbors = 5, knn.min_neighbors = 6;  // fewer points than asked for: none
  EXPECT_EQ(estimateNormals(PointCloud(pts), knn).valid, 0u);
  knn.neighbors = 6;
  EXPECT_EQ(estimateNormals(PointCloud(pts), knn).valid, pts.size());
  // On demand (ICP's host path) the same bits as all at once.
  knn.neighbors = 20, knn.min_neighbors = 5;
  const PointCloud street = sampleStreetScene(20000, 5, 1);
  const Normals all = estimateNormals(street, knn);
  NormalField field(street, knn);
  field.require({7, 19999, 4242, 7});
  for (std::uint32_t i : {7u, 19999u, 4242u})
    for (int a = 0; a < 4; ++a) EXPECT_EQ(field.normal(i)[a], all.nxyz[4 * i + a]) << i;
  knn.neighbors = 2;
  EXPECT_THROW(estimateNormals(street, knn), std::invalid_argument);
}

// A search grid of cell r / 2 = the normal radius is the normals' own grid:
// the field uses it (no second build of a large map) with the same normals;
// any other grid is passed over.
TEST(Normals, ReuseASearchGridOnlyWhenItIsTheirGrid) {
  const PointCloud cloud = sampleStreetScene(30000, 5, 1);
  NormalOptions o;
  o.radius = 0.5;
  const Normals own = estimateNormals(cloud, o);
  EXPECT_EQ(gridCell(1.0, 2, 300.0), gridCell(0.5, 1, 300.0));
  std::vector<std::uint32_t> all(cloud.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint32_t(i);
  for (int reach : {2, 3}) {
    const auto search = std::make_shared<const TargetGrid>(buildTargetGrid(cloud, 1.0, reach));
    EXPECT_EQ(sameGrid(*search, o.radius, 1), reach == 2);
    NormalField field(cloud, o, search);
    EXPECT_EQ(search.use_count(), reach == 2 ? 2 : 1) << "reach " << reach;
    field.require(all);
    ASSERT_EQ(field.normals().valid, own.valid);
    for (std::size_t k = 0; k < own.nxyz.size(); ++k) ASSERT_EQ(field.normals().nxyz[k], own.nxyz[k]) << k;
    field.reset(cloud, o);  // in its own memory, its own grid
    EXPECT_EQ(search.use_count(), 1);
    EXPECT_EQ(field.normals().valid, 0u);
  }
  // The cpu backend's point-to-plane ICP hands its grid to the normals.
  IterativeClosestPoint icp = planeIcp("cpu");
  icp.setInputTarget(cloud);
  icp.setInputSource(sampleStreetScene(2000, 5, 2));
  icp.align();
  EXPECT_EQ(icp.targetModel().grid.use_count(), 4)
      << "the model, the backend (as its model's and as the one it searches) and the normal field";
}

// Odometry's frame: the fine grid built before any align (beside the
// source's preparation), or both grids at once, then the coarse stage, then
// the fine. The coarse stage's normals take the fine grid (theirs: cells of
// r / 2), each align takes its grid as built, and the poses are the bits of
// an ICP that builds each grid at its align, on a second frame too (the grids
// in the last frame's memory).
TEST(Normals, TheCoarseStageTakesTheFineGridBuiltBeforeIt) {
  const PointCloud target = sampleStreetScene(30000, 5, 1), source = sampleStreetScene(2000, 5, 2);
  const PointCloud next_target = sampleStreetScene(25000, 5, 3);
  const Eigen::Matrix4f start = rigidMotion(0.02, 0, 0.01, {0.3, -0.2, 0});
  enum Built { AtAlign, Fine, Both };
  auto frames = [&](Built built) {
    IterativeClosestPoint icp = planeIcp("cpu");
    std::vector<Eigen::Matrix4f> poses;
    for (const PointCloud* t : {&target, &next_target}) {
      icp.setInputTarget(*t);
      icp.setInputSource(source);
      if (built == Fine) icp.prepareTargetGrid(1.0);
      if (built == Both) icp.prepareTargetGrids(3.0, 1.0);
      const TargetGrid* first = icp.targetModel().grid.get();
      if (t == &target) EXPECT_EQ(first != nullptr, built != AtAlign);
      const TargetGrid* fine = built == Both ? icp.targetModel().other_grid.get() : first;
      icp.setMaxCorrespondenceDistance(3.0);
      PointCloud moved;
      poses.push_back(icp.align(moved, start));
      if (built == Both) EXPECT_EQ(icp.targetModel().grid.get(), first) << "not rebuilt";
      if (built != AtAlign) {
        EXPECT_EQ(icp.targetModel().other_grid.get(), fine);
        EXPECT_EQ(icp.targetModel().other_grid.use_count(), 3) << "the spare, the model's other grid and the normals";
      }
      icp.setMaxCorrespondenceDistance(1.0);
      poses.push_back(icp.align(moved, poses.back()));
      if (built != AtAlign) EXPECT_EQ(icp.targetModel().grid.get(), fine) << "not rebuilt";
    }
    return poses;
  };
  const std::vector<Eigen::Matrix4f> built_at_align = frames(AtAlign);
  EXPECT_EQ(frames(Fine), built_at_align);
  EXPECT_EQ(frames(Both), built_at_align);
  // No coarse stage (KITTI's frames): the first align takes the grid as built.
  IterativeClosestPoint icp = planeIcp("cpu");
  icp.setInputTarget(target);
  icp.setInputSource(source);
  icp.prepareTargetGrid(1.0);
  const TargetGrid* fine = icp.targetModel().grid.get();
  icp.align();
  EXPECT_EQ(icp.targetModel().grid.get(), fine);
}

// The shared Jacobi eigen-solver (host and devices) against Eigen's, on
// covariances of random flattened neighbourhoods.
TEST(Normals, JacobiEigenvectorsEqualEigens) {
  std::mt19937 rng(11);
  std::normal_distribution<float> g(0, 1);
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::Matrix3f A = Eigen::Matrix3f::Zero();
    const Eigen::Vector3f scale(1.0f, 0.3f + 0.7f * std::fabs(g(rng)), 0.01f + 0.05f * std::fabs(g(rng)));
    const Eigen::Matrix3f R = Eigen::Quaternionf(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    for (int k = 0; k < 40; ++k) {
      const Eigen::Vector3f q = R * Eigen::Vector3f(g(rng), g(rng), g(rng)).cwiseProduct(scale);
      A += q * q.transpose() / 40.0f;
    }
    const float a6[6] = {A(0, 0), A(0, 1), A(0, 2), A(1, 1), A(1, 2), A(2, 2)};
    float n[3], ev[3];
    kernel::fpps_smallest_eigenvector(a6, n, ev);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> ref(A);
    EXPECT_NEAR(std::fabs(Eigen::Vector3f(n[0], n[1], n[2]).dot(ref.eigenvectors().col(0))), 1.0f, 1e-4f) << trial;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ev[k], ref.eigenvalues()(k), 1e-5f * ref.eigenvalues()(2)) << trial;
  }
}

class PointToPlane : public ::testing::TestWithParam<std::string> {};

TEST_P(PointToPlane, RecoversAKnownMotionOnASceneOfPlanes) {
  const PointCloud target = sampleStreetScene(60000, 3, 1, 0.0f);
  const Eigen::Matrix4f truth = rigidMotion(0.02, 0.003, -0.002, {0.3, -0.1, 0.02});
  const PointCloud source = transformed(sampleStreetScene(3000, 3, 7, 0.0f), Eigen::Matrix4f(truth.inverse()));
  IterativeClosestPoint icp = planeIcp(GetParam());
  icp.setTransformationEpsilon(1e-10);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  const Eigen::Matrix4f T = icp.align();
  EXPECT_TRUE(icp.hasConverged());
  // Different samples of the same surfaces: point-to-point would stop centimetres short.
  EXPECT_LT((T.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm(), 5e-3);
  EXPECT_GT(icp.getTargetNormals().valid, 100u);
}

TEST_P(PointToPlane, ASinglePlaneIsDegenerate) {
  std::vector<Eigen::Vector3f> plane;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) plane.emplace_back(0.1f * i, 0.1f * j, 0.0f);
  IterativeClosestPoint icp = planeIcp(GetParam());
  icp.setInputTarget(plane);
  icp.setInputSource(transformed(PointCloud(plane), rigidMotion(0, 0, 0, {0.05, 0.02, 0.03})));
  icp.align();
  EXPECT_EQ(icp.getStopReason(), StopReason::Degenerate) << "sliding along the plane is unobservable";
  EXPECT_FALSE(icp.hasConverged());
}

TEST_P(PointToPlane, UserSuppliedNormals) {
  std::vector<Eigen::Vector3f> pts, normals;
  for (int f = 0; f < 3; ++f)  // three orthogonal faces of a box corner
    for (int i = 0; i < 30; ++i)
      for (int j = 0; j < 30; ++j) {
        Eigen::Vector3f p(0.1f * i, 0.1f * j, 0);
        Eigen::Vector3f n(0, 0, 1);
        if (f == 1) p = {p.z(), p.x(), p.y()}, n = {1, 0, 0};
        if (f == 2) p = {p.y(), p.z(), p.x()}, n = {0, 1, 0};
        pts.push_back(p);
        normals.push_back(n);
      }
  const Eigen::Matrix4f truth = rigidMotion(0.01, 0, 0, {0.04, -0.03, 0.02});
  IterativeClosestPoint icp = planeIcp(GetParam());
  icp.setInputTarget(pts);
  icp.setTargetNormals(normals);
  icp.setInputSource(transformed(PointCloud(pts), Eigen::Matrix4f(truth.inverse())));
  icp.setTransformationEpsilon(1e-12);
  const Eigen::Matrix4f T = icp.align();
  EXPECT_LT((T.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm(), 1e-4);
  EXPECT_EQ(icp.getTargetNormals().valid, pts.size());
  icp.setTargetNormals({Eigen::Vector3f(0, 0, 1)});
  EXPECT_THROW(icp.align(), std::invalid_argument);
}

TEST_P(PointToPlane, KittiSeq07IsWithinACentimetreOfGroundTruth) {
  const std::string dir = test::dataDir() + "/kitti/sequences/07";
  FPPS_REQUIRE_FILE(dir);
  const Sequence seq = readSequence(dir);
  IterativeClosestPoint icp = planeIcp(GetParam());
  OdometryOptions o;
  o.constant_velocity = false;
  o.map = MapMode::Frame;
  const OdometryResult r = runOdometry(seq, icp, o);
  ASSERT_EQ(r.frames.size(), 4u);
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    const Pose err = seq.groundTruthMotion(i, i + 1).inverse() * r.frames[i].motion;
    std::cout << "[p2plane seq07] " << GetParam() << " pair " << i << "-" << i + 1 << ": "
              << err.block(0, 3, 3, 1).norm() * 100 << " cm, " << rotationAngleDeg(err) << " deg, "
              << r.frames[i].latency_ms << " ms\n";
    EXPECT_LT(err.block(0, 3, 3, 1).norm(), 0.01);
    EXPECT_LT(rotationAngleDeg(err), 0.05);
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, PointToPlane, ::testing::ValuesIn(test::runnableBackends()),
                         [](const auto& info) { return info.param; });

TEST(PointToPlane, BackendsAgree) {
  const PointCloud target = sampleStreetScene(30000, 4, 1),
                   source = transformed(sampleStreetScene(2000, 4, 2), rigidMotion(0.01, 0, 0, {0.2, 0, 0}));
  Eigen::Matrix4f ref;
  int ref_iterations = -1;
  for (const auto& backend : planeEngines()) {
    IterativeClosestPoint icp = planeIcp(backend);
    icp.setInputSource(source);
    icp.setInputTarget(target);
    const Eigen::Matrix4f T = icp.align();
    if (ref_iterations < 0) {
      ref = T;
      ref_iterations = icp.getIterations();
    }
    // The same normals (one arithmetic on host and device), the same integer
    // sums (fused on the device or built on the host): the same bits.
    EXPECT_EQ(icp.getIterations(), ref_iterations) << backend;
    EXPECT_EQ(T, ref) << backend;
    if (backend == "opencl-fused") {
      EXPECT_NE(icp.backend().description().find("point-to-plane fused"), std::string::npos)
          << icp.backend().description();
    }
  }
}

// k-nearest normals (estimated on the host, handed to every backend): the
// same bits on every backend, and not the radius' answer.
TEST(PointToPlane, KNearestNormalsGiveTheSameBitsOnEveryBackend) {
  const PointCloud target = sampleStreetScene(30000, 4, 1),
                   source = transformed(sampleStreetScene(2000, 4, 2), rigidMotion(0.01, 0, 0, {0.2, 0, 0}));
  std::optional<Eigen::Matrix4f> ref, radius;
  for (const auto& backend : planeEngines()) {
    IterativeClosestPoint icp = planeIcp(backend);
    icp.setInputSource(source);
    icp.setInputTarget(target);
    if (!radius) radius = icp.align();
    NormalOptions n;
    n.neighbors = 20;
    icp.setNormalOptions(n);
    const Eigen::Matrix4f T = icp.align();
    EXPECT_TRUE(icp.hasConverged()) << backend;
    EXPECT_NEAR((T.topRightCorner<3, 1>().norm()), 0.2, 0.02) << backend;  // undoes the 0.2 m
    if (!ref) ref = T;
    EXPECT_EQ(T, *ref) << backend;
    EXPECT_NE(T, *radius) << backend << ": the option changed nothing";
  }
}

// On the host, k-nearest normals come on demand, as radius normals do: after
// an align only the matched target points have one (a map's 60k points would
// cost every frame their whole search), each the bits the whole estimate gives.
TEST(PointToPlane, KNearestNormalsComeOnDemandWithTheWholeEstimatesBits) {
  const PointCloud target = sampleStreetScene(30000, 4, 1),
                   source = transformed(sampleStreetScene(2000, 4, 2), rigidMotion(0.01, 0, 0, {0.2, 0, 0}));
  IterativeClosestPoint icp = planeIcp("cpu");
  NormalOptions n;
  n.neighbors = 20;
  icp.setNormalOptions(n);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.align();
  const Normals& known = icp.getTargetNormals();
  const Normals whole = estimateNormals(target, n);
  ASSERT_EQ(known.nxyz.size(), whole.nxyz.size());
  EXPECT_GT(known.valid, 500u);
  EXPECT_LT(known.valid, target.size() / 4) << "normals of every point, not of the matched ones";
  std::size_t compared = 0;
  for (std::size_t i = 0; i < target.size(); ++i) {
    if (known.nxyz[4 * i + 3] == 0) continue;
    ++compared;
    for (int a = 0; a < 4; ++a) ASSERT_EQ(known.nxyz[4 * i + a], whole.nxyz[4 * i + a]) << "point " << i;
  }
  EXPECT_EQ(compared, known.valid);
}

// A Huber kernel against gross outliers (a quarter of the source moved by
// 0.3-0.8 m, still within the max distance): plain least squares is pulled
// off, Huber stays close; every backend gives the same bits.
TEST(PointToPlane, HuberResistsOutliers) {
  const Eigen::Matrix4f motion = rigidMotion(0.01, 0, 0.005, {0.25, -0.1, 0});
  const PointCloud target = sampleStreetScene(30000, 4, 1), clean = sampleStreetScene(2000, 4, 2);
  PointCloud source;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  for (std::size_t i = 0; i < clean.size(); ++i) {
    Eigen::Vector3f p = clean.point(i);
    if (i % 4 == 0) {
      const Eigen::Vector3f dir = Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized();
      p += dir * (0.55f + 0.25f * u(rng));
    }
    source.push_back(p);
  }
  source = transformed(source, motion);
  const Eigen::Matrix4f truth = motion.inverse();
  const auto error = [&](const Eigen::Matrix4f& T) {
    return (T.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm();
  };
  Eigen::Matrix4f ref;
  bool first = true;
  for (const auto& backend : planeEngines()) {
    IterativeClosestPoint plain = planeIcp(backend), robust = planeIcp(backend);
    robust.setHuberThreshold(0.05);
    for (IterativeClosestPoint* icp : {&plain, &robust}) {
      icp->setInputSource(source);
      icp->setInputTarget(target);
    }
    const Eigen::Matrix4f Tp = plain.align(), Tr = robust.align();
    EXPECT_LT(error(Tr), 0.5 * error(Tp)) << backend << ": plain " << error(Tp) << " m, Huber " << error(Tr) << " m";
    EXPECT_LT(error(Tr), 0.02) << backend;
    if (first) ref = Tr;
    first = false;
    EXPECT_EQ(Tr, ref) << backend;
  }
  IterativeClosestPoint icp = planeIcp("flann");
  EXPECT_THROW(icp.setHuberThreshold(-1), std::invalid_argument);
}

}  // namespace
// An ICP moved between aligns, its target with non-finite points (kept
// apart from the given cloud): the normals on demand, the model and GICP's
// covariances follow it, and it gives the answer it would have given.
TEST(PointToPlane, AMovedIcpKeepsItsTarget) {
  PointCloud target = sampleStreetScene(30000, 4, 1);
  for (std::size_t i = 0; i < target.size(); i += 97) target.data()[4 * i] = std::numeric_limits<float>::quiet_NaN();
  const PointCloud first = transformed(sampleStreetScene(2000, 4, 2), rigidMotion(0.01, 0, 0, {0.2, 0, 0})),
                   second = transformed(sampleStreetScene(2000, 4, 3), rigidMotion(0, 0.01, 0, {0, 0.2, 0}));
  for (Method method : {Method::PointToPlane, Method::Gicp}) {
    IterativeClosestPoint kept = test::paperIcp("cpu", method), moved = test::paperIcp("cpu", method);
    for (IterativeClosestPoint* icp : {&kept, &moved}) {
      icp->setInputTarget(target);
      icp->setInputSource(first);
      icp->align();
      icp->setInputSource(second);
    }
    IterativeClosestPoint there = std::move(moved);
    EXPECT_EQ(there.align(), kept.align()) << int(method);
  }
}

}  // namespace fpps
