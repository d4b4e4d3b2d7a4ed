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
#include "fpps/pass.h"
#include "fpps/point_cloud.h"
#include "fpps/target_model.h"

namespace fpps {

struct BackendOptions {
  std::string device;               // OpenCL: platform/device name or substring ("" = FPPS_OPENCL_DEVICE or first)
  std::string binary;               // prebuilt program (e.g. an .xclbin); "" = build from source
  std::string kernel_dir;           // load kernel sources from here instead of the embedded copies
  std::string variant;              // OpenCL kernel structure: "ndrange" (default) or "task" (FPGA-style)
  std::size_t work_group_size = 0;  // 0 = chosen per device
  std::size_t rows_per_item = 0;    // source points per work-item; 0 = chosen per device
  int threads = 0;                  // CPU threads: 0 = the backend's default (flann: 1, as PCL 1.13; cpu: all cores)
  std::string search;               // opencl: "grid" (default; exact within the max distance) or "brute"
  // opencl, point-to-plane: "on" (the device estimates every target normal
  // and sums the system in its pass), "off" (normals on demand and the sums
  // on the host: the same bits) or "" (on, except on CPU devices, where
  // every normal of a new target costs more than the whole alignment).
  std::string fused_plane;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  // Prepares the hardware (contexts, programs). Called once; align() calls it
  // when the user did not.
  virtual void initialize() {}
  // The target model and the source (finite points only), each prepared
  // (upload, tree, normals its cost asks for) once per call, not per pass.
  virtual void setTarget(const TargetModel& target) = 0;
  virtual void setSource(const PointCloud& source) = 0;
  // Whether its search uses a model's grid (TargetModel::grid): a caller
  // builds one only for backends that do.
  virtual bool searchesGrid() const { return false; }
  // One pass: s = T*source_i, t its nearest target point, kept where
  // |t - s|^2 <= max_squared_distance, the pass's cost summed over them.
  // False where the backend cannot fuse that cost (this time, or at all):
  // the caller then sums correspondences() on the host (the host adapter).
  virtual bool accumulate(const Pass& pass, PassSums& sums) = 0;
  // Point-to-point's moments: a pass every backend fuses.
  Moments moments(const Eigen::Matrix4f& T, double max_squared_distance);
  // The same correspondences one by one, in source order (for the host adapter, tests and tools).
  virtual Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) = 0;
  // The normals it estimated for its model's cost (read back; none where it estimated none).
  virtual Normals targetNormals() { return {}; }
  // What its searches did so far (zeros where the backend does not count).
  virtual SearchCounts searchCounts() const { return {}; }
  // A line describing what runs (device name, variant), for reports.
  virtual std::string description() const { return name(); }
};

// What BackendOptions' named choices may be (empty: the default, always),
// checked in one place: makeBackend and the opencl backend call
// checkBackendOptions (std::invalid_argument naming the choices).
const std::vector<std::string>& searchChoices();      // "grid", "brute"
const std::vector<std::string>& variantChoices();     // "ndrange", "task"
const std::vector<std::string>& fusedPlaneChoices();  // "on", "off"
void checkChoice(const std::string& value, const std::vector<std::string>& choices, const std::string& what);
void checkBackendOptions(const BackendOptions& options);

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
