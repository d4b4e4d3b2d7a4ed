// A cloud and its finite points: shared storage when all are finite, the
// finite subset and its given indices otherwise, the magnitude guard; and
// the ICP taking a shared target without a copy, with the same results.
#include "fpps/finite_cloud.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "fpps/icp.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

TEST(FiniteCloud, SharesTheGivenCloudWhenEveryPointIsFinite) {
  auto cloud = std::make_shared<const PointCloud>(test::randomCloud(100, 5, 1));
  FiniteCloud c;
  c.set(cloud, "target");
  EXPECT_EQ(&c.given(), cloud.get()) << "a shared cloud is not copied";
  EXPECT_EQ(&c.finite(), cloud.get()) << "nor are its finite points";
  EXPECT_EQ(c.skipped(), 0u);
  EXPECT_EQ(c.givenIndex(42), 42u);
  double largest = 0;
  for (std::size_t i = 0; i < cloud->size(); ++i) largest = std::max(largest, double(cloud->point(i).norm()));
  EXPECT_EQ(c.maxNorm(), largest);
  EXPECT_THROW(c.set(std::shared_ptr<const PointCloud>(), "target"), std::invalid_argument);
}

// A copied cloud refills the previous copy's memory (a frame's target, no
// fresh pages), and holds exactly the new points, however it was set before.
TEST(FiniteCloud, ACopyRefillsTheLastCopysMemory) {
  const PointCloud a = test::randomCloud(1000, 5, 1), b = test::randomCloud(1000, 5, 2);
  FiniteCloud c;
  c.set(a, "target");
  const float* storage = c.given().data();
  c.set(b, "target");
  EXPECT_EQ(c.given().data(), storage);
  ASSERT_EQ(c.given().size(), b.size());
  EXPECT_TRUE(std::equal(b.data(), b.data() + 4 * b.size(), c.given().data()));
  c.set(c.given(), "target");  // itself
  EXPECT_TRUE(std::equal(b.data(), b.data() + 4 * b.size(), c.given().data()));
  auto shared = std::make_shared<const PointCloud>(a);
  c.set(shared, "target");
  EXPECT_EQ(&c.given(), shared.get());
  c.set(b, "target");  // the shared cloud is left alone
  EXPECT_TRUE(std::equal(a.data(), a.data() + 4 * a.size(), shared->data()));
  EXPECT_TRUE(std::equal(b.data(), b.data() + 4 * b.size(), c.given().data()));
  EXPECT_NE(c.given().data(), shared->data());
}

TEST(FiniteCloud, KeepsTheFinitePointsAndTheirIndices) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  PointCloud cloud;
  cloud.push_back(nan, 0, 0);
  cloud.push_back(1, 2, 2);  // norm 3
  cloud.push_back(0, inf, 0);
  cloud.push_back(0, 0, 1);
  FiniteCloud c;
  c.set(cloud, "source");
  ASSERT_EQ(c.finite().size(), 2u);
  EXPECT_EQ(c.skipped(), 2u);
  EXPECT_EQ(c.givenIndex(0), 1u);
  EXPECT_EQ(c.givenIndex(1), 3u);
  EXPECT_EQ(c.finite().point(1), Eigen::Vector3f(0, 0, 1));
  EXPECT_EQ(c.maxNorm(), 3.0) << "non-finite points are not measured";
  PointCloud none;
  none.push_back(nan, nan, nan);
  c.set(none, "source");
  EXPECT_TRUE(c.finite().empty()) << "no finite point: none, not the given cloud";
  EXPECT_EQ(c.skipped(), 1u);
}

TEST(FiniteCloud, NamesAPointTooFarForFloats) {
  PointCloud cloud = test::randomCloud(10, 5, 2);
  cloud.push_back(0, 2e6f, 0);
  FiniteCloud c;
  try {
    c.set(cloud, "target");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("target point 10 lies over 1e6 m"), std::string::npos) << e.what();
  }
}

// A whole scan's survey runs in parts on two threads: what any part finds
// counts (the largest norm, a non-finite point, a point too far), wherever
// in the cloud it lies.
TEST(FiniteCloud, SurveysLargeCloudsWholeInParts) {
  const PointCloud base = test::randomCloud(120000, 5, 3);
  for (std::size_t at : {std::size_t(1000), std::size_t(60001), std::size_t(119999)}) {
    PointCloud cloud = base;
    cloud.data()[4 * at + 1] = 40.0f;  // the largest norm, >= 40
    FiniteCloud c;
    c.set(cloud, "target");
    EXPECT_EQ(c.maxNorm(), double(cloud.point(at).norm())) << at;
    EXPECT_EQ(c.skipped(), 0u);
    cloud.data()[4 * at] = std::numeric_limits<float>::quiet_NaN();
    c.set(cloud, "target");
    EXPECT_EQ(c.skipped(), 1u) << at;
    EXPECT_EQ(c.finite().size(), cloud.size() - 1);
    cloud.data()[4 * at] = 3e6f;
    EXPECT_THROW(c.set(cloud, "target"), std::invalid_argument) << at;
  }
}

TEST(FiniteCloud, IcpGivesTheSameResultForSharedClouds) {
  const PointCloud target = sampleStreetScene(20000, 3, 1);
  PointCloud source = sampleStreetScene(2000, 3, 2);
  source.data()[4 * 7] = std::numeric_limits<float>::quiet_NaN();  // a shared cloud's finite points are used
  IterativeClosestPoint copied("cpu"), shared("cpu");
  for (IterativeClosestPoint* icp : {&copied, &shared}) {
    icp->setMethod(Method::PointToPlane);
    icp->setMaxCorrespondenceDistance(1.0);
    icp->setTransformationMatrix(rigidMotion(0.02, 0, 0.01, {0.3, 0.1, 0}));
  }
  copied.setInputTarget(target);
  copied.setInputSource(source);
  shared.setInputTarget(std::make_shared<const PointCloud>(target));
  shared.setInputSource(std::make_shared<const PointCloud>(source));
  EXPECT_EQ(copied.align(), shared.align());
  EXPECT_EQ(copied.getIterations(), shared.getIterations());
  EXPECT_EQ(copied.getFitnessScore(), shared.getFitnessScore());
  EXPECT_THROW(shared.setInputSource(std::shared_ptr<const PointCloud>()), std::invalid_argument);
  EXPECT_THROW(shared.setInputTarget(std::shared_ptr<const PointCloud>()), std::invalid_argument);
}

}  // namespace
}  // namespace fpps
