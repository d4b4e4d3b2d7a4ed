#pragma once
#include <map>
#include <memory>

#include "cl_runtime.h"
#include "cloud/target_grid.h"
#include "fpps/backend.h"
#include "fpps/fixed_point_moments.h"

namespace fpps {

// A TargetGrid's arrays on the device, in FPPS_GRID_PARAMS' order
// (kernels/cl/fpps_grid_search.h).
struct DeviceGrid {
  cl::Buffer seg_table, seg_keys, span_start, x, y, z, original;
};

// The fused transform -> exact nearest neighbour -> accumulate pipeline on any
// OpenCL device, with two searches: "grid" (kernels/cl/grid_accumulate.cl,
// exact within the max distance; the default) and "brute"
// (kernels/cl/nn_accumulate.cl). Clouds go to the device once per
// setTarget/setSource (the grid once per target and distance); per iteration
// only the transform and scales go down, as kernel arguments, and the
// partial sums come back.
class OpenClBackend : public Backend {
 public:
  explicit OpenClBackend(const BackendOptions& options);
  std::string name() const override { return "opencl"; }
  std::string description() const override;
  void initialize() override;
  // A point-to-plane model on the grid search: its normals uploaded, or
  // estimated by kernels/cl/normals.cl, now.
  void setTarget(const TargetModel& target) override;
  void setSource(const PointCloud& source) override;
  bool searchesGrid() const override { return options_.search == "grid"; }
  // Point-to-point on either search; point-to-plane on the grid kernel, the
  // system's sums in the same pass as transform and search.
  bool accumulate(const Pass& pass, PassSums& sums) override;
  Correspondences correspondences(const Eigen::Matrix4f& T, double max_squared_distance) override;
  Normals targetNormals() override;

  // Of the last call: device time of the kernel (profiling events), wall time
  // from argument setting to read-back, and the search that ran.
  double lastKernelMs() const { return kernel_ms_; }
  double lastCallMs() const { return call_ms_; }
  const std::string& lastSearch() const { return last_search_; }
  const TargetGrid* grid() const { return grid_.get(); }

 private:
  struct Built {
    cl::Program program;
    cl::Kernel kernel;
  };
  cl::Kernel& kernel(const std::string& file, const std::string& name);
  cl::Buffer upload(const void* data, std::size_t bytes, const char* what);
  bool useGrid(double max_squared_distance);
  void resetHints();
  void prepareBrute();
  void uploadGrid();
  // Runs the search kernel: point-to-point with `plane` null, else point-to-plane with those scales.
  FixedPointScales run(const Eigen::Matrix4f& T, double max_squared_distance, const PlaneScales* plane = nullptr);
  struct PassArgs;
  void bindGridAccumulate(ocl::KernelArgs& args, const PassArgs& pass, const TargetGrid& g, const DeviceGrid& d) const;
  void bindNnAccumulate(ocl::KernelArgs& args, const PassArgs& pass, std::size_t blocks) const;
  void estimatePlaneNormals();
  bool accumulatePlane(const Pass& pass, PlaneSums& sums);
  bool fusesPlane() const;  // BackendOptions::fused_plane, or by device

  BackendOptions options_;
  std::unique_ptr<ocl::Session> session_;
  std::map<std::string, Built> built_;
  std::string build_options_;
  bool task_ = false;
  std::size_t rows_ = 0, work_group_ = 0, items_ = 0;
  MomentBounds bounds_;
  PointCloud target_;
  std::size_t n_source_ = 0, n_blocks_ = 0;
  cl::Buffer source_, partials_, best_index_, best_dist_, hints_;
  cl::Buffer cache_f_, cache_i_;                         // per source point (fpps_match_cache.h), with the hints
  cl::Buffer brute_x_, brute_y_, brute_z_;               // padded SoA, when brute force has run
  std::shared_ptr<const TargetGrid> model_grid_, grid_;  // the target model's; the one searched
  DeviceGrid device_grid_;
  std::string fallback_reason_, last_search_;
  std::vector<cl_long> partials_host_;
  std::vector<float> given_normals_;  // point-to-plane: uploaded as they are, if given
  NormalOptions normal_options_;
  bool plane_ = false;  // the model's cost is point-to-plane, on the grid
  cl::Buffer plane_normals_;
  double kernel_ms_ = 0, call_ms_ = 0;
};

}  // namespace fpps
