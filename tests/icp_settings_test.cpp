// The one settings struct: a new ICP starts from PCL's defaults, setSettings
// is each setter at once (the same answer, the same checks), and the
// defaults the command line and Python take are the paper's protocol.
#include "fpps/icp_settings.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <functional>

#include "fpps/icp.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"

namespace fpps {
namespace {

TEST(IcpSettings, DefaultsAreThePapersAndPclsAreItsOwn) {
  const IcpSettings paper;
  EXPECT_EQ(paper.max_correspondence_distance, 1.0);
  EXPECT_EQ(paper.max_iterations, 50);
  EXPECT_EQ(paper.transformation_epsilon, 1e-5);
  EXPECT_EQ(paper.method, Method::PointToPoint);
  EXPECT_EQ(IcpSettings::odometry().method, Method::PointToPlane);
  EXPECT_EQ(IcpSettings::odometry().max_iterations, paper.max_iterations);
  const IcpSettings fresh = IterativeClosestPoint("cpu").getSettings();  // PCL 1.13's IterativeClosestPoint
  EXPECT_EQ(fresh.max_correspondence_distance, std::sqrt(DBL_MAX));
  EXPECT_EQ(fresh.max_iterations, 10);
  EXPECT_EQ(fresh.transformation_epsilon, 0.0);
  EXPECT_EQ(fresh.rotation_epsilon, 0.0);
  EXPECT_EQ(fresh.euclidean_fitness_epsilon, -DBL_MAX);
  EXPECT_EQ(fresh.method, Method::PointToPoint);
  EXPECT_EQ(fresh.huber, 0.0);
  EXPECT_EQ(fresh.anderson, 0);
}

Eigen::Matrix4f alignPair(IterativeClosestPoint& icp) {
  const PointCloud target = sampleStreetScene(20000, 7, 1);
  const Eigen::Matrix4f truth = rigidMotion(0.03, 0.004, -0.003, {0.4, -0.2, 0.03});
  icp.setInputSource(transformed(randomSample(target, 2000, 3), Eigen::Matrix4f(truth.inverse())));
  icp.setInputTarget(target);
  return icp.align();
}

TEST(IcpSettings, SetSettingsGivesWhatEachSetterGives) {
  IcpSettings s;
  s.max_correspondence_distance = 0.8;
  s.max_iterations = 7;
  s.transformation_epsilon = 1e-7;
  s.rotation_epsilon = 0.9999;
  s.euclidean_fitness_epsilon = 1e-9;
  s.method = Method::PointToPlane;
  s.normals.radius = 0.9;
  s.huber = 0.05;
  s.anderson = 3;
  IterativeClosestPoint whole("cpu"), each("cpu");
  whole.setSettings(s);
  each.setMaxCorrespondenceDistance(0.8);
  each.setMaxIterationCount(7);
  each.setTransformationEpsilon(1e-7);
  each.setTransformationRotationEpsilon(0.9999);
  each.setEuclideanFitnessEpsilon(1e-9);
  each.setMethod(Method::PointToPlane);
  NormalOptions n;
  n.radius = 0.9;
  each.setNormalOptions(n);
  each.setHuberThreshold(0.05);
  each.setAndersonAcceleration(3);
  const IcpSettings back = whole.getSettings();
  EXPECT_EQ(back.max_correspondence_distance, 0.8);
  EXPECT_EQ(back.max_iterations, 7);
  EXPECT_EQ(back.transformation_epsilon, 1e-7);
  EXPECT_EQ(back.rotation_epsilon, 0.9999);
  EXPECT_EQ(back.euclidean_fitness_epsilon, 1e-9);
  EXPECT_EQ(back.method, Method::PointToPlane);
  EXPECT_EQ(back.normals.radius, 0.9);
  EXPECT_EQ(back.huber, 0.05);
  EXPECT_EQ(back.anderson, 3);
  EXPECT_TRUE(alignPair(whole) == alignPair(each));
  EXPECT_EQ(whole.getIterations(), each.getIterations());
  IterativeClosestPoint plain("cpu");
  plain.setSettings(IcpSettings{});
  EXPECT_FALSE(alignPair(plain) == alignPair(whole)) << "the settings change the answer";
}

TEST(IcpSettings, BadSettingsAreNamedAndLeaveNothingHalfSet) {
  const std::vector<std::pair<std::function<void(IcpSettings&)>, std::string>> bad = {
      {[](IcpSettings& s) { s.max_correspondence_distance = 0; }, "max correspondence distance"},
      {[](IcpSettings& s) { s.max_iterations = 0; }, "iteration"},
      {[](IcpSettings& s) { s.transformation_epsilon = NAN; }, "transformation epsilon"},
      {[](IcpSettings& s) { s.rotation_epsilon = 2; }, "rotation epsilon"},
      {[](IcpSettings& s) { s.normals.radius = -1; }, "normal radius"},
      {[](IcpSettings& s) { s.huber = -1; }, "Huber"},
      {[](IcpSettings& s) { s.anderson = 17; }, "Anderson"},
      {[](IcpSettings& s) { s.gicp.neighbors = 2; }, "GICP needs 3 to 1000 neighbours"},
      {[](IcpSettings& s) { s.gicp.neighbors = 1001; }, "GICP needs 3 to 1000 neighbours"},  // the CLI's bound too
      {[](IcpSettings& s) { s.gicp.epsilon = 0; }, "GICP epsilon"}};
  for (const auto& [spoil, name] : bad) {
    IcpSettings s;
    spoil(s);
    IterativeClosestPoint icp("cpu");
    try {
      icp.setSettings(s);
      ADD_FAILURE() << name << " was taken";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
    EXPECT_EQ(icp.getSettings().max_correspondence_distance, std::sqrt(DBL_MAX)) << name << ": half set";
    EXPECT_EQ(icp.getSettings().max_iterations, 10) << name << ": half set";
  }
  EXPECT_EQ(methodNamed("point-to-plane"), Method::PointToPlane);
  EXPECT_EQ(methodNamed("gicp"), Method::Gicp);
  EXPECT_EQ(methodName(Method::Gicp), "gicp");
  EXPECT_EQ(methodName(Method::PointToPoint), "point-to-point");
  try {
    methodNamed("plane-to-plane");
    ADD_FAILURE() << "an unknown method was taken";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const std::string& name : methodNames()) EXPECT_NE(what.find("'" + name + "'"), std::string::npos) << what;
    EXPECT_NE(what.find(" or '" + methodNames().back() + "', got 'plane-to-plane'"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace fpps
