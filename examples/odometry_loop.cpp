// LiDAR odometry over a KITTI sequence folder with fpps::Odometry, one scan
// at a time, as a robot's loop would run it; prints the drift when the
// sequence has ground truth.
//   odometry_loop SEQUENCE_DIR [MAX_FRAMES]
#include <fpps/evaluation.h>
#include <fpps/io.h>
#include <fpps/odometry.h>

#include <iostream>
#include <string>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: odometry_loop SEQUENCE_DIR [MAX_FRAMES]\n";
    return 2;
  }
  try {
    const fpps::Sequence seq = fpps::readSequence(argv[1]);
    const std::size_t frames = std::min(seq.scans.size(), argc > 2 ? std::stoul(argv[2]) : seq.scans.size());
    fpps::IterativeClosestPoint icp;  // FPPS_BACKEND, else cpu
    icp.setMethod(fpps::Method::PointToPlane);
    icp.setMaxCorrespondenceDistance(1.0);
    icp.setMaxIterationCount(50);
    icp.setTransformationEpsilon(1e-5);
    fpps::Odometry odometry(icp);  // constant velocity, frame to frame, 4096 points
    for (std::size_t i = 0; i < frames; ++i) {
      const fpps::Pose pose = odometry.registerFrame(fpps::readCloud(seq.scans[i]));
      std::cout << "frame " << i << ": x " << pose(0, 3) << " y " << pose(1, 3) << " z " << pose(2, 3) << "\n";
    }
    if (seq.ground_truth) {
      const fpps::Trajectory cam = fpps::toCameraPoses(odometry.poses(), seq.velo_to_cam, (*seq.ground_truth)[0]);
      const fpps::Trajectory gt(seq.ground_truth->begin(), seq.ground_truth->begin() + long(cam.size()));
      std::cout << "absolute trajectory error " << fpps::absoluteTrajectoryError(cam, gt) << " m over " << cam.size()
                << " frames\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "odometry_loop: " << e.what() << "\n";
    return 1;
  }
}
