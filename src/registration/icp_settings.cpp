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
  return s;
}

const std::vector<std::string>& methodNames() {
  static const std::vector<std::string> names = {"point-to-point", "point-to-plane"};
  return names;
}

std::string methodName(Method m) {
  return methodNames()[m == Method::PointToPlane ? 1 : 0];
}

Method methodNamed(const std::string& name) {
  if (name == methodNames()[0]) return Method::PointToPoint;
  if (name == methodNames()[1]) return Method::PointToPlane;
  throw std::invalid_argument("fpps: method must be 'point-to-point' or 'point-to-plane', got '" + name + "'");
}

}  // namespace fpps
