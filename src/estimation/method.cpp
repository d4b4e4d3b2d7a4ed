#include "fpps/method.h"

#include <stdexcept>

namespace fpps {

const std::vector<std::string>& methodNames() {
  static const std::vector<std::string> names = {"point-to-point", "point-to-plane", "gicp", "symmetric"};
  return names;
}

std::string methodName(Method m) {
  return methodNames()[std::size_t(m)];
}

Method methodNamed(const std::string& name) {
  std::string choices;
  for (std::size_t i = 0; i < methodNames().size(); ++i) {
    if (name == methodNames()[i]) return Method(i);
    choices += std::string(i == 0 ? "" : i + 1 == methodNames().size() ? " or " : ", ") + "'" + methodNames()[i] + "'";
  }
  throw std::invalid_argument("fpps: method must be " + choices + ", got '" + name + "'");
}

}  // namespace fpps
