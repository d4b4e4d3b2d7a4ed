#include "fpps/icp_settings.h"

#include <cmath>
#include <stdexcept>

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

const std::vector<std::string>& methodNames() {
  static const std::vector<std::string> names = {"point-to-point", "point-to-plane", "gicp"};
  return names;
}

std::string methodName(Method m) {
  return methodNames()[std::size_t(m)];
}

Method methodNamed(const std::string& name) {
  for (std::size_t i = 0; i < methodNames().size(); ++i)
    if (name == methodNames()[i]) return Method(i);
  throw std::invalid_argument("fpps: method must be 'point-to-point', 'point-to-plane' or 'gicp', got '" + name + "'");
}

}  // namespace fpps
