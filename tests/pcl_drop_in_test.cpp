// fpps/pcl.h: a PCL program switched by one include and one type name gives
// PCL's answer (same iterations, transforms within 1e-4 m / 1e-3 deg, the
// parity tolerances) on the bunny pair and a KITTI pair, for any point type.
#include <gtest/gtest.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <Eigen/Geometry>

#include "fpps/io.h"
#include "fpps/normals.h"
#include "fpps/pcl.h"
#include "fpps/sampling.h"
#include "test_data.h"

namespace fpps {
namespace {

template <typename PointT>
typename ::pcl::PointCloud<PointT>::Ptr toPcl(const PointCloud& c) {
  typename ::pcl::PointCloud<PointT>::Ptr out(new ::pcl::PointCloud<PointT>);
  for (std::size_t i = 0; i < c.size(); ++i) {
    PointT p;
    p.x = c.point(i).x(), p.y = c.point(i).y(), p.z = c.point(i).z();
    out->push_back(p);
  }
  return out;
}

template <typename PointT>
struct CountingPclIcp : ::pcl::IterativeClosestPoint<PointT, PointT> {
  int iterations() const { return this->nr_iterations_; }
};

// The same program twice: PCL's class, then the drop-in.
template <typename Icp, typename PointT>
Icp& configure(Icp& icp, const typename ::pcl::PointCloud<PointT>::Ptr& src,
               const typename ::pcl::PointCloud<PointT>::Ptr& tgt, ::pcl::PointCloud<PointT>& out,
               const Eigen::Matrix4f& guess) {
  icp.setInputSource(src);
  icp.setInputTarget(tgt);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  icp.align(out, guess);
  return icp;
}

void expectSame(const Eigen::Matrix4f& P, const Eigen::Matrix4f& F) {
  const double dt = (P.topRightCorner<3, 1>() - F.topRightCorner<3, 1>()).norm();
  const Eigen::Matrix3d dR = (P.topLeftCorner<3, 3>().transpose() * F.topLeftCorner<3, 3>()).cast<double>();
  EXPECT_LT(dt, 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(dR).angle() * 180 / M_PI, 1e-3);
}

template <typename PointT>
void expectDropInParity(const std::string& backend, const PointCloud& src, const PointCloud& tgt,
                        const Eigen::Matrix4f& guess = Eigen::Matrix4f::Identity()) {
  const auto s = toPcl<PointT>(src), t = toPcl<PointT>(tgt);
  ::pcl::PointCloud<PointT> pcl_out, fpps_out;
  CountingPclIcp<PointT> reference;
  configure(reference, s, t, pcl_out, guess);
  fpps::pcl::IterativeClosestPoint<PointT, PointT> icp(backend);
  configure(icp, s, t, fpps_out, guess);
  std::cout << "[drop-in] " << backend << ": PCL " << reference.iterations() << " iterations, fpps "
            << icp.getIterations() << "\n";
  EXPECT_EQ(icp.getIterations(), reference.iterations());
  EXPECT_EQ(icp.hasConverged(), reference.hasConverged());
  expectSame(reference.getFinalTransformation(), icp.getFinalTransformation());
  EXPECT_NEAR(icp.getFitnessScore(), reference.getFitnessScore(), 1e-4 * std::max(1.0, reference.getFitnessScore()));
  // align's output is the source moved by the final transform, as PCL's.
  ASSERT_EQ(fpps_out.size(), s->size());
  for (std::size_t i = 0; i < s->size(); i += 37)
    EXPECT_NEAR((fpps_out[i].getVector3fMap() - pcl_out[i].getVector3fMap()).norm(), 0.0, 2e-4);
}

class PclDropIn : public ::testing::TestWithParam<std::string> {};

TEST_P(PclDropIn, BunnyPairGivesPclsResult) {
  const std::string a = test::dataDir() + "/pcl/bun0.pcd", b = test::dataDir() + "/pcl/bun4.pcd";
  FPPS_REQUIRE_FILE(a);
  FPPS_REQUIRE_FILE(b);
  expectDropInParity<::pcl::PointXYZ>(GetParam(), readCloud(b), readCloud(a));
}

TEST_P(PclDropIn, KittiPairGivesPclsResultForOtherPointTypes) {
  const std::string t = test::kittiScan("07", 0), s = test::kittiScan("07", 1);
  FPPS_REQUIRE_FILE(t);
  FPPS_REQUIRE_FILE(s);
  const PointCloud src = randomSample(readCloud(s), 4096, 1), tgt = readCloud(t);
  expectDropInParity<::pcl::PointXYZI>(GetParam(), src, tgt);
  Eigen::Matrix4f guess = Eigen::Matrix4f::Identity();
  guess(0, 3) = 0.05f;  // align(output, guess) takes the guess as PCL does
  expectDropInParity<::pcl::PointXYZRGB>(GetParam(), src, tgt, guess);
}

struct CountingPclIcpN : ::pcl::IterativeClosestPointWithNormals<::pcl::PointNormal, ::pcl::PointNormal> {
  int iterations() const { return nr_iterations_; }
};

TEST_P(PclDropIn, WithNormalsReadsTheTargetsNormalFields) {
  const std::string t = test::kittiScan("07", 0), s = test::kittiScan("07", 1);
  FPPS_REQUIRE_FILE(t);
  FPPS_REQUIRE_FILE(s);
  const PointCloud target = readCloud(t), source = randomSample(readCloud(s), 4096, 1);
  NormalOptions wide;  // not what fpps would estimate by itself (0.5 m): the fields must be read
  wide.radius = 1.5;
  const Normals normals = estimateNormals(target, wide);
  auto pt = toPcl<::pcl::PointNormal>(target), ps = toPcl<::pcl::PointNormal>(source);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < target.size(); ++i) {
    const bool ok = normals.nxyz[4 * i + 3] > 0;
    (*pt)[i].normal_x = ok ? normals.nxyz[4 * i] : nan;
    (*pt)[i].normal_y = ok ? normals.nxyz[4 * i + 1] : nan;
    (*pt)[i].normal_z = ok ? normals.nxyz[4 * i + 2] : nan;
  }
  for (auto& p : *ps) p.normal_x = 0, p.normal_y = 0, p.normal_z = 1;
  ::pcl::PointCloud<::pcl::PointNormal> a, b;
  CountingPclIcpN reference;
  configure(reference, ps, pt, a, Eigen::Matrix4f::Identity());
  fpps::pcl::IterativeClosestPointWithNormals<::pcl::PointNormal> icp(GetParam());
  configure(icp, ps, pt, b, Eigen::Matrix4f::Identity());
  EXPECT_EQ(icp.engine().getMethod(), Method::PointToPlane);
  EXPECT_EQ(icp.getIterations(), reference.iterations());
  expectSame(reference.getFinalTransformation(), icp.getFinalTransformation());
}

// Different source and target point types, PCL's other stops and the last
// step: each as PCL's own class gives it. (PCL 1.13's ICP does not compile
// for two point types, its correspondence search takes the target's: its
// answer is the one for the same coordinates as PointXYZ both.)

template <typename Icp, typename Src, typename Tgt>
void runWithStops(Icp& icp, const typename ::pcl::PointCloud<Src>::Ptr& src,
                  const typename ::pcl::PointCloud<Tgt>::Ptr& tgt, double transformation_epsilon,
                  double fitness_epsilon, double rotation_epsilon) {
  icp.setInputSource(src);
  icp.setInputTarget(tgt);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(transformation_epsilon);
  icp.setEuclideanFitnessEpsilon(fitness_epsilon);
  icp.setTransformationRotationEpsilon(rotation_epsilon);
  ::pcl::PointCloud<Src> out;
  icp.align(out);
}

TEST_P(PclDropIn, MixedPointTypesOtherStopsAndTheLastStepAsPcl) {
  const std::string t = test::kittiScan("07", 0), s = test::kittiScan("07", 1);
  FPPS_REQUIRE_FILE(t);
  FPPS_REQUIRE_FILE(s);
  const PointCloud source = randomSample(readCloud(s), 4096, 1), target = readCloud(t);
  const auto src = toPcl<::pcl::PointXYZI>(source);
  const auto pcl_src = toPcl<::pcl::PointXYZ>(source);
  const auto tgt = toPcl<::pcl::PointXYZ>(target);
  struct Stops {
    double transformation, fitness, rotation;
  };
  std::vector<int> seen;
  // The last: PCL sums the rotation's cosine in float, which reads 1 for the
  // last steps' rotations, so a cosine threshold of 1 - 1e-12 stops it as 0 would.
  for (const Stops stops : {Stops{0, 1e-4, 0}, Stops{0, 1e-5, 0}, Stops{1e-5, 0, 1 - 1e-12}}) {
    CountingPclIcp<::pcl::PointXYZ> reference;
    runWithStops<decltype(reference), ::pcl::PointXYZ, ::pcl::PointXYZ>(reference, pcl_src, tgt, stops.transformation,
                                                                        stops.fitness, stops.rotation);
    fpps::pcl::IterativeClosestPoint<::pcl::PointXYZI, ::pcl::PointXYZ> icp(GetParam());
    runWithStops<decltype(icp), ::pcl::PointXYZI, ::pcl::PointXYZ>(icp, src, tgt, stops.transformation, stops.fitness,
                                                                   stops.rotation);
    std::cout << "[drop-in stops] epsilons: transformation " << stops.transformation << ", fitness " << stops.fitness
              << ", rotation 1 - " << 1 - stops.rotation << ": PCL " << reference.iterations() << " iterations, fpps "
              << icp.getIterations() << " (" << toString(icp.getStopReason()) << ")\n";
    EXPECT_EQ(icp.getIterations(), reference.iterations());
    EXPECT_EQ(icp.hasConverged(), reference.hasConverged());
    EXPECT_NEAR(icp.getFitnessScore(), reference.getFitnessScore(), 1e-4 * std::max(1.0, reference.getFitnessScore()));
    expectSame(reference.getFinalTransformation(), icp.getFinalTransformation());
    expectSame(reference.getLastIncrementalTransformation(), icp.getLastIncrementalTransformation());
    EXPECT_NE(icp.getLastIncrementalTransformation(), Eigen::Matrix4f::Identity());
    seen.push_back(icp.getIterations());
  }
  EXPECT_LT(seen[0], seen[1]) << "a looser fitness epsilon stops sooner";
}

TEST(PclDropInErrors, EmptyAndMissingCloudsThrowNamingTheProblem) {
  fpps::pcl::IterativeClosestPoint<::pcl::PointXYZ, ::pcl::PointXYZ> icp("cpu");
  ::pcl::PointCloud<::pcl::PointXYZ> out;
  EXPECT_THROW(icp.align(out), std::invalid_argument);
  icp.setInputSource(::pcl::PointCloud<::pcl::PointXYZ>::Ptr(new ::pcl::PointCloud<::pcl::PointXYZ>));
  icp.setInputTarget(toPcl<::pcl::PointXYZ>(test::randomCloud(100, 1, 1)));
  try {
    icp.align(out);
    FAIL() << "an empty source aligned";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("source"), std::string::npos) << e.what();
  }
}

// Generalized-ICP against pcl::GeneralizedIterativeClosestPoint, both from
// the same clouds with their own covariances (20 neighbours, epsilon 1e-3).
// PCL minimises by BFGS, fpps by Gauss-Newton, so the iterations differ.
// PCL's BFGS stalls short of the minimum even with tight tolerances (restarted
// at its answer it stays; fpps started there returns to its own): measured
// 0.1 mm / 0.055 deg apart on the bunny, 1.0 mm / 0.0024 deg on KITTI. So:
// within 2 mm / 0.1 deg of PCL's answer, and fpps's answer is one PCL keeps.
void expectGicpParity(const PointCloud& src, const PointCloud& tgt) {
  ::pcl::GeneralizedIterativeClosestPoint<::pcl::PointXYZ, ::pcl::PointXYZ> reference;
  reference.setInputSource(toPcl<::pcl::PointXYZ>(src));
  reference.setInputTarget(toPcl<::pcl::PointXYZ>(tgt));
  reference.setMaxCorrespondenceDistance(1.0);
  reference.setMaximumIterations(100);
  reference.setTransformationEpsilon(1e-7);
  reference.setRotationEpsilon(1e-7);
  reference.setTranslationGradientTolerance(1e-9);
  reference.setRotationGradientTolerance(1e-9);
  reference.setMaximumOptimizerIterations(200);
  ::pcl::PointCloud<::pcl::PointXYZ> out;
  reference.align(out);
  reference.align(out, reference.getFinalTransformation());  // a fresh BFGS from where the first stalled
  const Eigen::Matrix4f P = reference.getFinalTransformation();
  for (const std::string& backend : test::runnableBackends()) {
    pcl::GeneralizedIterativeClosestPoint<::pcl::PointXYZ, ::pcl::PointXYZ> gicp(backend);
    gicp.setInputSource(toPcl<::pcl::PointXYZ>(src));
    gicp.setInputTarget(toPcl<::pcl::PointXYZ>(tgt));
    gicp.setMaxCorrespondenceDistance(1.0);
    gicp.setMaximumIterations(100);
    gicp.setTransformationEpsilon(1e-7);
    gicp.setRotationEpsilon(1e-7);
    gicp.align(out);
    const Eigen::Matrix4f T = gicp.getFinalTransformation();
    const double dt = (P.topRightCorner<3, 1>() - T.topRightCorner<3, 1>()).norm();
    const Eigen::Matrix3d dR = (P.topLeftCorner<3, 3>().transpose() * T.topLeftCorner<3, 3>()).cast<double>();
    const double deg = Eigen::AngleAxisd(dR).angle() * 180 / M_PI;
    std::cout << "[parity gicp] " << backend << ": fpps " << gicp.getIterations() << " iterations ("
              << toString(gicp.getStopReason()) << "); |dt| = " << dt << " m, rotation " << deg << " deg\n";
    EXPECT_TRUE(gicp.hasConverged()) << backend;
    EXPECT_LT(dt, 2e-3) << backend;
    EXPECT_LT(deg, 0.1) << backend;
    reference.align(out, T);
    EXPECT_LT((reference.getFinalTransformation() - T).cwiseAbs().maxCoeff(), 1e-5) << backend;
  }
}

TEST(PclDropInGicp, BunnyPair) {
  const std::string a = test::dataDir() + "/pcl/bun0.pcd", b = test::dataDir() + "/pcl/bun4.pcd";
  FPPS_REQUIRE_FILE(a);
  FPPS_REQUIRE_FILE(b);
  expectGicpParity(readCloud(b), readCloud(a));
}

TEST(PclDropInGicp, KittiSeq07Frame1To0) {
  const std::string t = test::kittiScan("07", 0), s = test::kittiScan("07", 1);
  FPPS_REQUIRE_FILE(t);
  FPPS_REQUIRE_FILE(s);
  expectGicpParity(randomSample(readCloud(s), 4096, 1), readCloud(t));
}

// A program that sets nothing gets PCL's behaviour: its defaults (IcpSettings::pcl()) are PCL's.
TEST(PclDropInDefaults, AreThoseOfPclsIcp) {
  ::pcl::IterativeClosestPoint<::pcl::PointXYZ, ::pcl::PointXYZ> theirs;  // its getters are not const
  const fpps::pcl::IterativeClosestPoint<::pcl::PointXYZ, ::pcl::PointXYZ> ours("cpu");
  EXPECT_EQ(ours.getMaxCorrespondenceDistance(), theirs.getMaxCorrespondenceDistance());
  EXPECT_EQ(ours.getMaximumIterations(), theirs.getMaximumIterations());
  EXPECT_EQ(ours.getTransformationEpsilon(), theirs.getTransformationEpsilon());
  EXPECT_EQ(ours.getTransformationRotationEpsilon(), theirs.getTransformationRotationEpsilon());
  EXPECT_EQ(ours.getEuclideanFitnessEpsilon(), theirs.getEuclideanFitnessEpsilon());
}

INSTANTIATE_TEST_SUITE_P(AllBackends, PclDropIn, ::testing::ValuesIn(test::runnableBackends()),
                         [](const auto& info) { return info.param; });

TEST(PclDropInDefaults, GicpHasThoseOfPclsGicp) {
  ::pcl::GeneralizedIterativeClosestPoint<::pcl::PointXYZ, ::pcl::PointXYZ> theirs;  // its getters are not const
  const pcl::GeneralizedIterativeClosestPoint<::pcl::PointXYZ, ::pcl::PointXYZ> ours("cpu");
  EXPECT_EQ(ours.getCorrespondenceRandomness(), theirs.getCorrespondenceRandomness());
  EXPECT_EQ(ours.getMaximumOptimizerIterations(), theirs.getMaximumOptimizerIterations());
  EXPECT_NEAR(ours.getRotationEpsilon(), theirs.getRotationEpsilon(), 1e-12);
  EXPECT_NEAR(ours.getTransformationEpsilon(), theirs.getTransformationEpsilon(), 1e-15);
  EXPECT_EQ(ours.getMaxCorrespondenceDistance(), theirs.getMaxCorrespondenceDistance());
  EXPECT_EQ(ours.getMaximumIterations(), theirs.getMaximumIterations());
}

}  // namespace
}  // namespace fpps
