// fpps against PCL 1.13's own IterativeClosestPoint on the same points with
// the paper's settings: same iteration count, same transform (1e-4 m, 1e-3 deg).
#include <gtest/gtest.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include <Eigen/Geometry>
#include <limits>

#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/normals.h"
#include "fpps/sampling.h"
#include "test_data.h"

namespace fpps {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const PointCloud& c) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  for (std::size_t i = 0; i < c.size(); ++i) out->push_back({c.point(i).x(), c.point(i).y(), c.point(i).z()});
  return out;
}

struct Outcome {
  Eigen::Matrix4f T;
  int iterations;
  bool converged;
  double fitness;
};

// PCL 1.13 has no public iteration getter; the counter is protected.
struct CountingIcp : pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> {
  int iterations() const { return nr_iterations_; }
};

Outcome runPcl(const PointCloud& src, const PointCloud& tgt) {
  CountingIcp icp;
  icp.setInputSource(toPcl(src));
  icp.setInputTarget(toPcl(tgt));
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  pcl::PointCloud<pcl::PointXYZ> out;
  icp.align(out);
  return {icp.getFinalTransformation(), icp.iterations(), icp.hasConverged(), icp.getFitnessScore()};
}

Outcome runFpps(const std::string& backend, const PointCloud& src, const PointCloud& tgt) {
  IterativeClosestPoint icp(backend);
  icp.setInputSource(src);
  icp.setInputTarget(tgt);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  const Eigen::Matrix4f T = icp.align();
  return {T, icp.getIterations(), icp.hasConverged(), icp.getFitnessScore()};
}

void expectParity(const std::string& backend, const PointCloud& src, const PointCloud& tgt) {
  const Outcome p = runPcl(src, tgt), f = runFpps(backend, src, tgt);
  const double dt = (p.T.topRightCorner<3, 1>() - f.T.topRightCorner<3, 1>()).norm();
  const Eigen::Matrix3d dR = (p.T.topLeftCorner<3, 3>().transpose() * f.T.topLeftCorner<3, 3>()).cast<double>();
  const double deg = Eigen::AngleAxisd(dR).angle() * 180 / M_PI;
  std::cout << "[parity] " << backend << ": PCL " << p.iterations << " iterations, fpps " << f.iterations
            << "; |dt| = " << dt << " m, rotation " << deg << " deg\n";
  EXPECT_EQ(f.iterations, p.iterations);
  EXPECT_EQ(f.converged, p.converged);
  EXPECT_LT(dt, 1e-4);
  EXPECT_LT(deg, 1e-3);
  EXPECT_NEAR(f.fitness, p.fitness, 1e-4 * std::max(1.0, p.fitness));
}

class PclParity : public ::testing::TestWithParam<std::string> {};

TEST_P(PclParity, BunnyPair) {
  const std::string a = test::dataDir() + "/pcl/bun0.pcd", b = test::dataDir() + "/pcl/bun4.pcd";
  FPPS_REQUIRE_FILE(a);
  FPPS_REQUIRE_FILE(b);
  expectParity(GetParam(), readCloud(b), readCloud(a));
}

// The paper's protocol: frame i+1 sampled to 4096 points against full frame i.
void kittiPair(const std::string& backend, const std::string& seq, int frame) {
  const std::string t = test::kittiScan(seq, frame), s = test::kittiScan(seq, frame + 1);
  FPPS_REQUIRE_FILE(t);
  FPPS_REQUIRE_FILE(s);
  expectParity(backend, randomSample(readCloud(s), 4096, 1), readCloud(t));
}

TEST_P(PclParity, KittiSeq07Frame1To0) {
  kittiPair(GetParam(), "07", 0);
}
TEST_P(PclParity, KittiSeq07Frame3To2) {
  kittiPair(GetParam(), "07", 2);
}
TEST_P(PclParity, KittiSeq00Frame1To0) {
  kittiPair(GetParam(), "00", 0);
}

// Point-to-plane against pcl::IterativeClosestPointWithNormals (LLS), both
// given the same target normals. PCL sums its system in double from float
// products and inverts it; fpps rounds each product to fixed point: the
// tolerance (1e-4 m, 1e-3 deg, as for point-to-point) covers that.
struct CountingIcpN : pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> {
  int iterations() const { return nr_iterations_; }
};

TEST_P(PclParity, PointToPlaneKittiSeq07) {
  const std::string t = test::kittiScan("07", 0), s = test::kittiScan("07", 1);
  FPPS_REQUIRE_FILE(t);
  const PointCloud target = readCloud(t), source = randomSample(readCloud(s), 4096, 1);
  const Normals normals = estimateNormals(target);
  pcl::PointCloud<pcl::PointNormal>::Ptr pt(new pcl::PointCloud<pcl::PointNormal>),
      ps(new pcl::PointCloud<pcl::PointNormal>);
  std::vector<Eigen::Vector3f> given;
  for (std::size_t i = 0; i < target.size(); ++i) {
    pcl::PointNormal p;
    p.x = target.point(i).x(), p.y = target.point(i).y(), p.z = target.point(i).z();
    const bool ok = normals.nxyz[4 * i + 3] > 0;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    p.normal_x = ok ? normals.nxyz[4 * i] : nan, p.normal_y = ok ? normals.nxyz[4 * i + 1] : nan;
    p.normal_z = ok ? normals.nxyz[4 * i + 2] : nan;
    pt->push_back(p);
    given.emplace_back(ok ? normals.nxyz[4 * i] : 0, ok ? normals.nxyz[4 * i + 1] : 0,
                       ok ? normals.nxyz[4 * i + 2] : 0);
  }
  for (std::size_t i = 0; i < source.size(); ++i) {
    pcl::PointNormal p;
    p.x = source.point(i).x(), p.y = source.point(i).y(), p.z = source.point(i).z();
    p.normal_x = 0, p.normal_y = 0, p.normal_z = 1;
    ps->push_back(p);
  }
  CountingIcpN pcl_icp;
  pcl_icp.setInputSource(ps);
  pcl_icp.setInputTarget(pt);
  pcl_icp.setMaximumIterations(50);
  pcl_icp.setMaxCorrespondenceDistance(1.0);
  pcl_icp.setTransformationEpsilon(1e-5);
  pcl::PointCloud<pcl::PointNormal> out;
  pcl_icp.align(out);
  IterativeClosestPoint icp(GetParam());
  icp.setMethod(Method::PointToPlane);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.setTargetNormals(given);
  const Eigen::Matrix4f T = icp.align(), P = pcl_icp.getFinalTransformation();
  const double dt = (P.topRightCorner<3, 1>() - T.topRightCorner<3, 1>()).norm();
  const Eigen::Matrix3d dR = (P.topLeftCorner<3, 3>().transpose() * T.topLeftCorner<3, 3>()).cast<double>();
  const double deg = Eigen::AngleAxisd(dR).angle() * 180 / M_PI;
  std::cout << "[parity p2plane] " << GetParam() << ": PCL " << pcl_icp.iterations() << " iterations, fpps "
            << icp.getIterations() << "; |dt| = " << dt << " m, rotation " << deg << " deg\n";
  EXPECT_EQ(icp.getIterations(), pcl_icp.iterations());
  EXPECT_LT(dt, 1e-4);
  EXPECT_LT(deg, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, PclParity, ::testing::ValuesIn(test::runnableBackends()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace fpps
