#pragma once
// The per-iteration work of ICP behind one interface: transform the source by
// T, find each point's exact nearest target point, keep those within the
// maximum distance and accumulate their moments. Backends are policies (as
// small_gicp's reductions); the loop, the estimation and the convergence tests
// are shared by all of them.
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "fpps/align_profile.h"
#include "fpps/moments.h"
#include "fpps/normals.h"
#include "fpps/plane_system.h"
#include "fpps/point_cloud.h"

namespace fpps {

struct TargetGrid;  // the exact search's grid (internal)

struct BackendOptions {
  std::string device;               // OpenCL: platform/device name or substring ("" = FPPS_OPENCL_DEVICE or first)
  std::string binary;               // prebuilt program (e.g. an .xclbin); "" = build from source
  std::string kernel_dir;           // load kernel sources from here instead of the embedded copies
  std::string variant;              // OpenCL kernel structure: "ndrange" (default) or "task" (FPGA-style)
  std::size_t work_group_size = 0;  // 0 = chosen per device
  std::size_t rows_per_item = 0;    // source points per work-item; 0 = chosen per device
  int threads = 0;                  // CPU threads: 0 = the backend's default (flann: 1, as PCL 1.13; cpu: all cores)
  std::string search;               // opencl: "grid" (default; exact within the max distance) or "brute"
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  // Prepares the hardware (contexts, programs). Called once; align() calls it
  // when the user did not.
  virtual void initialize() {}
  // Clouds hold finite points only; each is prepared (tree build, upload)
  // once per call, not per iteration.
  virtual void setTarget(const PointCloud& target) = 0;
  virtual void setSource(const PointCloud& source) = 0;
  // Builds what the search needs for this distance (a grid, ...) before the
  // first iteration, so target preparation is timed as preparation.
  virtual void prepareSearch(double /*max_squared_distance*/) {}
  // Moments of the correspondences (s = T*source_i, its nearest target t)
  // with |t - s|^2 <= max_squared_distance.
  virtual Moments accumulate(const Eigen::Matrix4f& T, double max_squared_distance) = 0;
  // The same correspondences one by one, in source order (for tests and tools).
  virtual Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) = 0;
  // Point-to-plane in the backend's own fused pass (transform, search and
  // the linear system's sums), where it can. setPlaneNormals gives the
  // target's normals (given: 4 floats per target point, w = 0 where none;
  // null: the backend estimates them with `options`, now, so the caller
  // times it as preparation) and says whether the backend takes the method
  // on; accumulatePlane then fills `sums` (same layout and scales as
  // addPlane) or returns false where it cannot this time (a brute-force
  // fallback, say): the caller builds the system from correspondences().
  virtual bool setPlaneNormals(const Normals* /*given*/, const NormalOptions& /*options*/) { return false; }
  virtual bool accumulatePlane(const Eigen::Matrix4f& /*T*/, double /*max_squared_distance*/, const PlaneScales& /*k*/,
                               PlaneSums& /*sums*/) {
    return false;
  }
  // The grid the backend searches the current target with, on the host,
  // where it has one: normal estimation over the same cloud reuses it when
  // it is the grid it would build itself (no second build of a large map).
  virtual std::shared_ptr<const TargetGrid> searchGrid() const { return nullptr; }
  // The normals setPlaneNormals made the backend use (read back).
  virtual Normals planeNormals() { return {}; }
  // What its searches did so far (zeros where the backend does not count).
  virtual SearchCounts searchCounts() const { return {}; }
  // A line describing what runs (device name, variant), for reports.
  virtual std::string description() const { return name(); }
};

// The names this build knows ("flann", "opencl", ...).
std::vector<std::string> availableBackends();
// FPPS_BACKEND if set, otherwise "cpu" (the exact grid on all cores; the same results as "flann").
std::string defaultBackendName();
// Throws std::invalid_argument naming the available backends for an unknown name.
std::unique_ptr<Backend> makeBackend(const std::string& name, const BackendOptions& options = {});

// The largest float f with f <= threshold: comparing a float squared distance
// with it is exactly PCL's double comparison.
float floatThreshold(double threshold);

}  // namespace fpps
