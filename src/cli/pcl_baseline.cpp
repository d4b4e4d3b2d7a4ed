#include "pcl_baseline.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#ifdef FPPS_WITH_PCL_BASELINE
#include <pcl/point_types.h>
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
struct CountingIcp : pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> {
  int iterations() const { return nr_iterations_; }
};
double ms(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

bool pclAvailable() {
  return true;
}

PclRun runPclIcp(const PointCloud& source, const PointCloud& target, const Eigen::Matrix4f& guess, int max_iterations,
                 double max_distance, double epsilon) {
  const auto src = toPcl(source), tgt = toPcl(target);
  PclRun r;
  auto t0 = std::chrono::steady_clock::now();
  pcl::search::KdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(tgt);
  r.prep_ms = ms(t0);
  CountingIcp icp;
  icp.setInputSource(src);
  icp.setInputTarget(tgt);
  icp.setMaximumIterations(max_iterations);
  icp.setMaxCorrespondenceDistance(max_distance);
  icp.setTransformationEpsilon(epsilon);
  pcl::PointCloud<pcl::PointXYZ> out;
  t0 = std::chrono::steady_clock::now();
  icp.align(out, guess);  // builds its own tree, as every PCL user's align does
  r.align_ms = ms(t0);
  r.iterations = icp.iterations();
  r.converged = icp.hasConverged();
  r.rmse = std::sqrt(icp.getFitnessScore(max_distance * max_distance));
  r.transform = icp.getFinalTransformation();
  return r;
}
#else
bool pclAvailable() {
  return false;
}
PclRun runPclIcp(const PointCloud&, const PointCloud&, const Eigen::Matrix4f&, int, double, double) {
  throw std::runtime_error("fpps: this build has no PCL (install libpcl-dev and reconfigure)");
}
#endif

}  // namespace fpps::cli
