#pragma once
// The costs ICP can minimise, by name: one enum, one table of names
// (src/estimation/method.cpp), one cost object each
// (src/estimation/cost_registry.cpp).
#include <string>
#include <vector>

namespace fpps {

// Point-to-point (the paper's and PCL's IterativeClosestPoint),
// point-to-plane (PCL's IterativeClosestPointWithNormals with
// TransformationEstimationPointToPlaneLLS) or Generalized-ICP (Segal et al.,
// plane-to-plane: PCL's GeneralizedIterativeClosestPoint, small_gicp's GICP)
// or symmetric point-to-plane (Rusinkiewicz 2019: both clouds' normals).
// All use the same correspondence search, convergence tests and determinism.
enum class Method { PointToPoint, PointToPlane, Gicp, Symmetric };

// "point-to-point", "point-to-plane", "gicp", "symmetric": the names the CLI and Python take.
const std::vector<std::string>& methodNames();
std::string methodName(Method m);
Method methodNamed(const std::string& name);  // std::invalid_argument naming the choices

}  // namespace fpps
