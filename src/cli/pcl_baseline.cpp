#include "pcl_baseline.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#ifdef FPPS_WITH_PCL_BASELINE
#include <pcl/common/io.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#endif

namespace fpps::cli {

#ifdef FPPS_WITH_PCL_BASELINE
namespace {
pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const PointCloud& c) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  out->reserve(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) out->push_back({c.point(i).x(), c.point(i).y(), c.point(i).z()});
  return out;
}
// PCL 1.13 keeps its iteration count protected.
template <typename Icp>
struct Counting : Icp {
  int iterations() const { return this->nr_iterations_; }
};

double ms(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

template <typename Point, typename Icp>
void runAndReport(Icp& icp, const typename pcl::PointCloud<Point>::Ptr& src,
                  const typename pcl::PointCloud<Point>::Ptr& tgt, const Eigen::Matrix4f& guess, int max_iterations,
                  double max_distance, double epsilon, std::chrono::steady_clock::time_point start, PclRun& r) {
  using Matrix = typename Icp::Matrix4;
  icp.setInputSource(src);
  icp.setInputTarget(tgt);
  icp.setMaximumIterations(max_iterations);
  icp.setMaxCorrespondenceDistance(max_distance);
  icp.setTransformationEpsilon(epsilon);
  pcl::PointCloud<Point> out;
  icp.align(out, Matrix(guess.cast<typename Matrix::Scalar>()));  // builds its own tree, as every PCL user's align does
  r.align_ms = ms(start);  // the fitness score below is not part of the frame's latency
  r.iterations = icp.iterations();
  r.converged = icp.hasConverged();
  r.rmse = std::sqrt(icp.getFitnessScore(max_distance * max_distance));
  r.transform = icp.getFinalTransformation().template cast<float>();
  r.last_step = icp.getLastIncrementalTransformation().template cast<float>();
}

template <typename Scalar>
PclRun runIn(const PointCloud& source, const PointCloud& target, const Eigen::Matrix4f& guess, int max_iterations,
             double max_distance, double epsilon, double normal_radius, int gicp_neighbors) {
  const auto src = toPcl(source), tgt = toPcl(target);
  PclRun r;
  if (gicp_neighbors > 0) {
    Counting<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ, Scalar>> icp;
    icp.setCorrespondenceRandomness(gicp_neighbors);
    icp.setRotationEpsilon(std::sqrt(2 * epsilon));
    r.prep_ms = 0;  // its trees and covariances are built inside align
    const auto t0 = std::chrono::steady_clock::now();
    runAndReport<pcl::PointXYZ>(icp, src, tgt, guess, max_iterations, max_distance, std::sqrt(epsilon), t0, r);
    return r;
  }
  auto t0 = std::chrono::steady_clock::now();
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(tgt);
  r.prep_ms = ms(t0);
  if (!(normal_radius > 0)) {
    Counting<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ, Scalar>> icp;
    t0 = std::chrono::steady_clock::now();
    runAndReport<pcl::PointXYZ>(icp, src, tgt, guess, max_iterations, max_distance, epsilon, t0, r);
    return r;
  }
  t0 = std::chrono::steady_clock::now();
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(tgt);
  ne.setSearchMethod(tree);
  ne.setRadiusSearch(normal_radius);
  ne.setViewPoint(0, 0, 0);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  pcl::PointCloud<pcl::PointNormal>::Ptr tn(new pcl::PointCloud<pcl::PointNormal>),
      sn(new pcl::PointCloud<pcl::PointNormal>);
  pcl::concatenateFields(*tgt, normals, *tn);
  pcl::copyPointCloud(*src, *sn);
  r.prep_ms = ms(t0);  // the normals: the preparation point-to-plane adds
  Counting<pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal, Scalar>> icp;
  runAndReport<pcl::PointNormal>(icp, sn, tn, guess, max_iterations, max_distance, epsilon, t0, r);
  return r;
}
}  // namespace

bool pclAvailable() {
  return true;
}

PclRun runPclIcp(const PointCloud& source, const PointCloud& target, const Eigen::Matrix4f& guess, int max_iterations,
                 double max_distance, double epsilon, double normal_radius, bool in_double, int gicp_neighbors) {
  return in_double ? runIn<double>(source, target, guess, max_iterations, max_distance, epsilon, normal_radius,
                                   gicp_neighbors)
                   : runIn<float>(source, target, guess, max_iterations, max_distance, epsilon, normal_radius,
                                  gicp_neighbors);
}
#else
bool pclAvailable() {
  return false;
}
PclRun runPclIcp(const PointCloud&, const PointCloud&, const Eigen::Matrix4f&, int, double, double, double, bool, int) {
  throw std::runtime_error("fpps: this build has no PCL (install libpcl-dev and reconfigure)");
}
#endif

}  // namespace fpps::cli
