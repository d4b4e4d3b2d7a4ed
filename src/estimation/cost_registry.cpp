// Every cost, one line each: the method it implements and its factory.
#include <stdexcept>
#include <string>

#include "estimation/cost.h"
#include "fpps/method.h"

#define FPPS_COSTS(X) X(PointToPoint) X(PointToPlane) X(Gicp) X(Symmetric)

namespace fpps {

#define FPPS_DECLARE_COST(name) std::unique_ptr<Cost> make##name##Cost();
FPPS_COSTS(FPPS_DECLARE_COST)

std::unique_ptr<Cost> makeCost(Method method) {
#define FPPS_MAKE_COST(name) \
  if (method == Method::name) return make##name##Cost();
  FPPS_COSTS(FPPS_MAKE_COST)
  throw std::invalid_argument("fpps: no cost for method " + std::to_string(int(method)));
}

}  // namespace fpps
