// A PCL program registering two PCD scans, written the usual way. Built
// with -DWITH_FPPS it is the same program switched to fpps: the two marked
// lines are the whole change.
//   register_{pcl,fpps} SOURCE.pcd TARGET.pcd
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <iomanip>
#include <iostream>
#ifdef WITH_FPPS
#include <fpps/pcl.h>                                                        // was: #include <pcl/registration/icp.h>
using Icp = fpps::pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>;  // was: pcl::IterativeClosestPoint<...>
#else
#include <pcl/registration/icp.h>
using Icp = pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>;
#endif

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: " << argv[0] << " SOURCE.pcd TARGET.pcd\n";
    return 2;
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr source(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr target(new pcl::PointCloud<pcl::PointXYZ>);
  if (pcl::io::loadPCDFile(argv[1], *source) < 0 || pcl::io::loadPCDFile(argv[2], *target) < 0) return 1;

  Icp icp;
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setMaximumIterations(50);
  icp.setTransformationEpsilon(1e-5);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align(aligned);

  std::cout << std::setprecision(9) << "converged " << icp.hasConverged() << "\nfitness " << icp.getFitnessScore()
            << "\ntransformation\n"
            << icp.getFinalTransformation() << "\n";
  return icp.hasConverged() ? 0 : 1;
}
