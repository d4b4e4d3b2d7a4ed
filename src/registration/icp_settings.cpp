#include "fpps/icp_settings.h"

#include <cmath>

namespace fpps {

IcpSettings IcpSettings::pcl() {
  IcpSettings s;
  s.max_correspondence_distance = std::sqrt(DBL_MAX);
  s.max_iterations = 10;
  s.transformation_epsilon = 0;
  return s;
}

IcpSettings IcpSettings::odometry() {
  IcpSettings s;
  s.method = Method::PointToPlane;
  s.stop_alternating = true;
  return s;
}

IcpSettings IcpSettings::pclGicp() {
  IcpSettings s;
  s.method = Method::Gicp;
  s.max_correspondence_distance = 5.0;
  s.max_iterations = 200;
  // PCL stops when no entry of the transform moves by more than 5e-4 (translation, m) or 2e-3
  // (rotation): about |dt| <= 5e-4 and an angle <= 2e-3 rad in fpps's tests.
  s.transformation_epsilon = 5e-4 * 5e-4;
  s.rotation_epsilon = std::cos(2e-3);
  s.gicp.optimizer_iterations = 20;
  return s;
}

}  // namespace fpps
