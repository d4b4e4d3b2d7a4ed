#include <map>

#include "commands.h"
#include "validators.h"

namespace fpps::cli {

void IcpFlags::add(CLI::App& app) {
  app.add_option("--backend", backend, "backend: flann, cpu, opencl, xrt (or FPPS_BACKEND)");
  app.add_option("--device", options.device, "OpenCL platform/device name or substring (or FPPS_OPENCL_DEVICE)");
  app.add_option("--kernel-variant", options.variant, "OpenCL kernel structure: ndrange or task")
      ->check(CLI::IsMember(variantChoices()));
  app.add_option("--work-group-size", options.work_group_size, "OpenCL work-group size (0 = per device)");
  app.add_option("--kernel-dir", options.kernel_dir, "load OpenCL kernel sources from this directory");
  app.add_option("--xclbin", options.binary,
                 "prebuilt program: an .xclbin for the xrt backend (or for opencl on Xilinx's platform)");
  app.add_option("--search", options.search, "opencl search: grid (exact within the max distance) or brute")
      ->check(CLI::IsMember(searchChoices()));
  app.add_option("--threads", options.threads, "CPU threads (flann: 1 by default, as PCL; cpu: all cores)")
      ->check(Positive);
  std::map<std::string, Method> methods;
  std::string names;
  for (const std::string& name : methodNames()) {
    methods[name] = methodNamed(name);
    names += (names.empty() ? "" : ", ") + name;
  }
  app.add_option("--method", method,
                 "the cost: " + names + " (default " + methodName(Method::PointToPoint) + ", the paper's and PCL's)")
      ->transform(CLI::CheckedTransformer(methods));
  app.add_option("--normal-radius", normals.radius, "point-to-plane: neighbourhood radius for target normals (m)")
      ->check(Positive);
  app.add_option("--normal-neighbors", normals.neighbors,
                 "point-to-plane: target normals from this many nearest points instead (0: the radius; >= 3)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--gicp-neighbors", gicp.neighbors, "gicp: each point's covariance from this many nearest points")
      ->check(CLI::Range(kMinGicpNeighbors, kMaxGicpNeighbors));
  app.add_option("--huber", huber, "point-to-plane: Huber robust threshold on residuals (m; 0: none)")
      ->check(NonNegative);
  app.add_option("--anderson", anderson,
                 "Anderson acceleration over this many steps (0: off, PCL's iterations; fewer iterations when on)")
      ->check(CLI::Range(0, kMaxAndersonHistory));
  app.add_option("--max-iterations", max_iterations, "maximum ICP iterations")->check(Positive);
  app.add_option("--max-correspondence-distance", max_correspondence_distance,
                 "reject correspondences farther than this (m)")
      ->check(Positive);
  app.add_option("--transformation-epsilon", transformation_epsilon, "convergence threshold on |dt|^2")
      ->check(NonNegative);
}

void IcpFlags::apply(IterativeClosestPoint& icp) const {
  icp.setSettings(*this);
}

double millisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace fpps::cli
