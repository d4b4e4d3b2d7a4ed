// Aligns two point-cloud files (KITTI .bin, PCD, PLY) with the paper's
// settings and prints the transform: fpps from an installed package.
//   align_files SOURCE TARGET [BACKEND]
#include <fpps/icp.h>
#include <fpps/io.h>
#include <fpps/sampling.h>

#include <iomanip>
#include <iostream>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: align_files SOURCE TARGET [BACKEND]\n";
    return 2;
  }
  try {
    fpps::IterativeClosestPoint icp(argc > 3 ? argv[3] : fpps::defaultBackendName());
    icp.setInputSource(fpps::randomSample(fpps::readCloud(argv[1]), 4096, 1));  // the paper's 4096 points
    icp.setInputTarget(fpps::readCloud(argv[2]));
    icp.setMaxCorrespondenceDistance(1.0);
    icp.setMaxIterationCount(50);
    icp.setTransformationEpsilon(1e-5);
    const Eigen::Matrix4f T = icp.align();
    std::cout << std::setprecision(9) << "backend " << icp.backend().name() << ", " << icp.getIterations() << " iterations, "
              << fpps::toString(icp.getStopReason()) << ", converged " << icp.hasConverged() << "\n"
              << T << "\n";
    return icp.hasConverged() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "align_files: " << e.what() << "\n";
    return 1;
  }
}
