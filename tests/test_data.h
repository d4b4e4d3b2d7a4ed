#pragma once
// Locating ../shared/data (or FPPS_DATA_DIR). A test that needs real data and
// does not find it says so: it is skipped with the path, and it fails when
// FPPS_REQUIRE_DATA=1 (as in CI), so a missing data set never passes silently.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <random>
#include <string>

#include "fpps/backend.h"
#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/point_cloud.h"

namespace fpps::test {

inline std::string dataDir() {
  const char* env = std::getenv("FPPS_DATA_DIR");
  return (env && *env) ? env : FPPS_DEFAULT_DATA_DIR;
}

inline bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

inline bool dataRequired() {
  const char* env = std::getenv("FPPS_REQUIRE_DATA");
  return env && std::string(env) == "1";
}

inline std::string kittiScan(const std::string& seq, int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d.bin", frame);
  return dataDir() + "/kitti/sequences/" + seq + "/velodyne/" + name;
}

// The backends that run on this machine: all built ones but "xrt", which
// needs an Alveo card (its own tests use XRT's noop shim).
inline std::vector<std::string> runnableBackends() {
  std::vector<std::string> out;
  for (const auto& b : availableBackends())
    if (b != "xrt") out.push_back(b);
  return out;
}

// n points uniform in [-extent, extent]^3.
inline PointCloud randomCloud(std::size_t n, float extent, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.push_back(u(rng), u(rng), u(rng));
  return c;
}

// Points within `jitter` (per axis) of targets 0, every, 2 every, ...:
// sources that keep their correspondences.
inline PointCloud nearTargets(const PointCloud& target, std::size_t count, std::size_t every, float jitter,
                              unsigned seed) {
  PointCloud near;
  const PointCloud noise = randomCloud(count, jitter, seed);
  for (std::size_t i = 0; i < count; ++i) near.push_back(target.point(i * every) + noise.point(i));
  return near;
}

// The paper's settings (50 iterations, 1.0 m, 1e-5; the C++ defaults are PCL's).
inline IterativeClosestPoint paperIcp(const std::string& backend, Method method = Method::PointToPoint,
                                      const BackendOptions& options = {}) {
  IterativeClosestPoint icp(backend, options);
  icp.setMethod(method);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(1.0);
  icp.setTransformationEpsilon(1e-5);
  return icp;
}

}  // namespace fpps::test

// Skips (or fails under FPPS_REQUIRE_DATA=1) when `path` is missing.
#define FPPS_REQUIRE_FILE(path)                                                    \
  do {                                                                             \
    if (!::fpps::test::exists(path)) {                                             \
      if (::fpps::test::dataRequired()) FAIL() << "test data missing: " << (path); \
      GTEST_SKIP() << "test data missing: " << (path) << " (set FPPS_DATA_DIR)";   \
    }                                                                              \
  } while (0)
