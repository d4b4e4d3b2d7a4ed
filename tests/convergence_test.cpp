#include "fpps/convergence.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <set>
#include <string>

#include "fpps/synthetic.h"

namespace fpps {
namespace {

Eigen::Matrix4d motion(double angle, double tx) {
  return rigidMotion(angle, 0, 0, {tx, 0, 0}).cast<double>();
}

ConvergenceCriteria paper() {
  return ConvergenceCriteria::fromIcpParameters(50, 1e-5, 0.0, -1.79769313486231570e+308);
}

TEST(Convergence, Pcl113MapsRotationEpsilonZeroToOneMinusTransformationEpsilon) {
  EXPECT_DOUBLE_EQ(paper().rotation_threshold, 1.0 - 1e-5);
  EXPECT_DOUBLE_EQ(ConvergenceCriteria::fromIcpParameters(10, 1e-5, 0.9999, 0).rotation_threshold, 0.9999);
  EXPECT_DOUBLE_EQ(paper().translation_threshold, 1e-5);
}

TEST(Convergence, StopsAtTheIterationCapFirst) {
  ConvergenceCheck c(paper());
  EXPECT_EQ(c.update(49, motion(0.1, 1.0), 1.0), StopReason::NotConverged);
  EXPECT_EQ(c.update(50, motion(0.1, 1.0), 0.5), StopReason::MaxIterations);
  EXPECT_TRUE(isConverged(StopReason::MaxIterations));
}

TEST(Convergence, TransformationTestComparesSquaredTranslationAndRotationCosine) {
  // |t|^2 = 9e-6 <= 1e-5 and a tiny rotation: converged.
  EXPECT_EQ(ConvergenceCheck(paper()).update(1, motion(1e-4, 3e-3), 1.0), StopReason::Transformation);
  // |t| = 3.2 mm: |t|^2 = 1.024e-5 > 1e-5 (the threshold is on the square, not on |t|).
  EXPECT_EQ(ConvergenceCheck(paper()).update(1, motion(0, 3.2e-3), 1.0), StopReason::NotConverged);
  // Small translation but 0.3 degrees: cos = 0.999986 < 0.99999.
  EXPECT_EQ(ConvergenceCheck(paper()).update(1, motion(0.3 * M_PI / 180, 0), 1.0), StopReason::NotConverged);
}

TEST(Convergence, AbsoluteMseTestIsAlwaysOnButNeverOnTheFirstIteration) {
  ConvergenceCheck c(paper());
  EXPECT_EQ(c.update(1, motion(0.1, 1), 0.25), StopReason::NotConverged);
  EXPECT_EQ(c.update(2, motion(0.1, 1), 0.25 + 1e-13), StopReason::AbsoluteMse);
}

TEST(Convergence, RelativeMseTestIsOffUnlessSet) {
  ConvergenceCheck off(paper());
  EXPECT_EQ(off.update(1, motion(0.1, 1), 1.0), StopReason::NotConverged);
  EXPECT_EQ(off.update(2, motion(0.1, 1), 0.9999), StopReason::NotConverged);
  ConvergenceCheck on(ConvergenceCriteria::fromIcpParameters(50, 1e-5, 0, 1e-3));
  EXPECT_EQ(on.update(1, motion(0.1, 1), 1.0), StopReason::NotConverged);
  EXPECT_EQ(on.update(2, motion(0.1, 1), 0.9995), StopReason::RelativeMse);
}

TEST(Convergence, AlternationStopsATwoCycleWhereAskedForAndOnlyThere) {
  // A 4.4 mm step out and the same step back (a correspondence at the max distance going in and
  // out): each fails the transformation test, the two together pass it. The MSE alternates too.
  const Eigen::Matrix4d out = motion(5.6e-4, 4.4e-3), back = out.inverse();
  ConvergenceCheck pcl(paper());
  ConvergenceCheck asked(ConvergenceCriteria::fromIcpParameters(50, 1e-5, 0.0, -1.79769313486231570e+308, true));
  for (int i = 1; i <= 49; ++i)
    ASSERT_EQ(pcl.update(i, i % 2 ? out : back, i % 2 ? 0.1613 : 0.1629), StopReason::NotConverged) << i;
  EXPECT_EQ(asked.update(1, out, 0.1613), StopReason::NotConverged);
  EXPECT_EQ(asked.update(2, back, 0.1629), StopReason::Alternating);
  EXPECT_TRUE(isConverged(StopReason::Alternating));
  // Two steps the same way are progress, not a cycle.
  ConvergenceCheck onward(ConvergenceCriteria::fromIcpParameters(50, 1e-5, 0.0, -1.79769313486231570e+308, true));
  EXPECT_EQ(onward.update(1, out, 0.1613), StopReason::NotConverged);
  EXPECT_EQ(onward.update(2, out, 0.1629), StopReason::NotConverged);
  EXPECT_EQ(toString(StopReason::Alternating), "alternating between two poses");
}

TEST(Convergence, NotConvergedReasons) {
  EXPECT_FALSE(isConverged(StopReason::NotEnoughCorrespondences));
  EXPECT_FALSE(isConverged(StopReason::Degenerate));
  EXPECT_FALSE(isConverged(StopReason::NotStarted));
}

// One table: every reason has its own key (Python's) and prose (C++'s).
TEST(Convergence, EveryStopReasonHasItsOwnKeyAndText) {
  std::set<std::string> keys, texts;
  for (int i = 0; i <= int(StopReason::Alternating); ++i) {
    keys.insert(stopReasonKey(StopReason(i)));
    texts.insert(toString(StopReason(i)));
  }
  EXPECT_EQ(keys.size(), std::size_t(StopReason::Alternating) + 1);
  EXPECT_EQ(texts.size(), keys.size());
  EXPECT_EQ(keys.count("unknown") + texts.count("unknown"), 0u);
  EXPECT_EQ(stopReasonKey(StopReason::NotEnoughCorrespondences), "not_enough_correspondences");
  EXPECT_EQ(stopReasonKey(StopReason(99)), "unknown");
}

}  // namespace
}  // namespace fpps
