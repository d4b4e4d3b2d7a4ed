#include "opencl_backend.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "backend/inliers.h"
#include "backend/on_chip_capacity.h"
#include "backend/padded_target.h"
#include "cloud/kernel_math.h"
#include "cloud/normal_grid.h"
#include "embedded_kernels.h"
#include "fpps/io.h"

namespace fpps {
namespace {

std::string kernelDir(const BackendOptions& o) {
  if (!o.kernel_dir.empty()) return o.kernel_dir;
  const char* env = std::getenv("FPPS_KERNEL_DIR");
  return env ? env : "";
}

std::string searchMode(const BackendOptions& o) {
  std::string s = o.search;
  if (s.empty())
    if (const char* env = std::getenv("FPPS_SEARCH")) s = env;
  // A prebuilt program (an .xclbin on Xilinx's platform) holds the brute-force task kernel.
  if (s.empty()) s = o.binary.empty() ? "grid" : "brute";
  checkChoice(s, searchChoices(), "search");
  return s;
}

std::string megabytes(double bytes) {
  return std::to_string(static_cast<long long>(bytes / (1 << 20))) + " MiB";
}

template <typename T>
cl::Buffer readWrite(const cl::Context& c, const std::vector<T>& v) {
  return cl::Buffer(c, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(T), const_cast<T*>(v.data()));
}

template <typename T>
cl::Buffer readOnly(const cl::Context& c, const std::vector<T>& v) {
  return cl::Buffer(c, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(T), const_cast<T*>(v.data()));
}

cl_float4 row(const Eigen::Matrix4f& T, int r) {
  return cl_float4{{T(r, 0), T(r, 1), T(r, 2), T(r, 3)}};
}

DeviceGrid toDevice(const cl::Context& c, const TargetGrid& g) {
  return {readOnly(c, g.seg_table), readOnly(c, g.seg_keys), readOnly(c, g.span_start), readOnly(c, g.x),
          readOnly(c, g.y),         readOnly(c, g.z),        readOnly(c, g.original)};
}

// FPPS_GRID_PARAMS (kernels/cl/fpps_grid_search.h), every kernel that searches a grid.
void bindGrid(ocl::KernelArgs& args, const TargetGrid& g, int reach, const DeviceGrid& d) {
  args << cl_float4{{g.origin[0], g.origin[1], g.origin[2], g.cell}}
       << cl_float4{{g.inv_cell, g.slack, g.cell_x, g.inv_cell_x}}
       << cl_int4{{g.dims[0], g.dims[1], g.dims[2], cl_int(g.seg_mask)}} << cl_int(reach) << d.seg_table << d.seg_keys
       << d.span_start << d.x << d.y << d.z << d.original;
}

}  // namespace

static_assert(FPPS_COST_MOMENTS == int(FusedCost::Moments) && FPPS_COST_PLANE == int(FusedCost::PointToPlane),
              "the kernels' pass ids are FusedCost's");

// One pass's per-call arguments, as the kernels take them.
struct OpenClBackend::PassArgs {
  cl_float4 rows[3], origin, scales;
  cl_uint cost;               // the fused pass: FPPS_COST_MOMENTS or FPPS_COST_PLANE
  const cl::Buffer* normals;  // point-to-plane's (null for the other pass)
  float huber;
};

// grid_accumulate's signature, in order (kernels/cl/grid_accumulate.cl).
void OpenClBackend::bindGridAccumulate(ocl::KernelArgs& args, const PassArgs& p, const TargetGrid& g,
                                       const DeviceGrid& d) const {
  args << source_ << cl_uint(n_source_);
  bindGrid(args, g, g.reach, d);
  args << p.rows[0] << p.rows[1] << p.rows[2] << p.origin << p.scales << p.cost;
  if (p.normals)
    args << *p.normals;
  else
    args.absentBuffer();
  args << p.huber << partials_ << hints_ << cache_f_ << cache_i_ << best_index_ << best_dist_;
}

// nn_accumulate's (FPPS_ARGS in kernels/cl/nn_accumulate.cl).
void OpenClBackend::bindNnAccumulate(ocl::KernelArgs& args, const PassArgs& p, std::size_t blocks) const {
  args << source_ << cl_uint(n_source_) << brute_x_ << brute_y_ << brute_z_ << cl_uint(blocks) << p.rows[0] << p.rows[1]
       << p.rows[2] << p.origin << p.scales << partials_ << best_index_ << best_dist_;
}

OpenClBackend::OpenClBackend(const BackendOptions& options) : options_(options) {
  checkBackendOptions(options_);
  options_.search = searchMode(options_);
}

std::string OpenClBackend::description() const {
  if (!session_) return "opencl (not initialized)";
  std::string d = "opencl on " + session_->device.label() + " (" + options_.search + " search, " +
                  (task_ ? "task" : "ndrange") + ", " + std::to_string(rows_) + " rows/item, work-group " +
                  std::to_string(work_group_);
  if (grid_) d += "; " + grid_->describe();
  if (options_.search == "grid") d += fusesPlane() ? "; point-to-plane fused" : "; point-to-plane summed on the host";
  if (!fallback_reason_.empty()) d += "; " + fallback_reason_;
  return d + ")";
}

void OpenClBackend::initialize() {
  if (session_) return;
  auto session = std::make_unique<ocl::Session>(ocl::selectDevice(options_.device));
  const ocl::Device& d = session->device;
  task_ = options_.variant == "task" || (options_.variant.empty() && !options_.binary.empty());
  // CPUs: several rows per work-item amortise each target load and give the
  // vectoriser independent work; GPUs want many light work-items.
  rows_ = task_ ? 1 : options_.rows_per_item ? options_.rows_per_item : (d.is_cpu() ? 8 : 1);
  work_group_ = task_ ? 1 : options_.work_group_size ? options_.work_group_size : (d.is_cpu() ? 4 : 64);
  if (work_group_ > d.max_work_group)
    throw ocl::Error("fpps: work-group size " + std::to_string(work_group_) + " exceeds the maximum of " + d.label() +
                     " (" + std::to_string(d.max_work_group) + ")");
  const std::string dir = kernelDir(options_);
  // Build options are split at spaces (PoCL passes quotes through to the compiler as part of the path).
  if (dir.find_first_of(" \t\"'") != std::string::npos)
    throw std::invalid_argument("fpps: kernel folder '" + dir +
                                "' has a space or quote, which OpenCL build options cannot carry: move or link it");
  // Correctly rounded division and square root, where the device offers
  // them, make its normals the host's to the bit.
  const cl_device_fp_config fp = ocl::guarded("querying the device's float support",
                                              [&] { return d.device.getInfo<CL_DEVICE_SINGLE_FP_CONFIG>(); });
  build_options_ = "-cl-std=CL1.2 -DFPPS_ROWS=" + std::to_string(rows_) + (task_ ? " -DFPPS_TASK=1" : "") +
                   ((fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) ? " -cl-fp32-correctly-rounded-divide-sqrt" : "") +
                   (dir.empty() ? "" : " -I " + dir);
  session_ = std::move(session);
  // Build the default search's kernel now, so start-up cost and build errors come here.
  kernel(options_.search == "grid" ? "grid_accumulate.cl" : "nn_accumulate.cl",
         options_.search == "grid" ? "grid_accumulate" : "nn_accumulate");
}

cl::Kernel& OpenClBackend::kernel(const std::string& file, const std::string& name) {
  auto it = built_.find(name);
  if (it != built_.end()) return it->second.kernel;
  const std::string dir = kernelDir(options_);
  Built b;
  b.program = !options_.binary.empty()
                  ? ocl::loadBinaryProgram(*session_, options_.binary, build_options_)
                  : ocl::buildProgram(*session_, dir.empty() ? embeddedKernel(file) : readFileBytes(dir + "/" + file),
                                      build_options_);
  b.kernel = ocl::guarded("creating kernel " + name, [&] { return cl::Kernel(b.program, name.c_str()); });
  const std::size_t most = ocl::guarded("querying kernel " + name, [&] {
    return b.kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(session_->device.device);
  });
  if (work_group_ > most)
    throw ocl::Error("fpps: work-group size " + std::to_string(work_group_) + " exceeds what " +
                     session_->device.label() + " allows for " + name + " (" + std::to_string(most) + ")");
  return built_.emplace(name, std::move(b)).first->second.kernel;
}

cl::Buffer OpenClBackend::upload(const void* data, std::size_t bytes, const char* what) {
  const ocl::Device& d = session_->device;
  if (bytes > d.max_allocation)
    throw ocl::Error(std::string("fpps: the ") + what + " needs a " + megabytes(double(bytes)) + " buffer; " +
                     d.label() + " allows at most " + megabytes(double(d.max_allocation)) + " per buffer");
  return ocl::guarded(std::string("uploading the ") + what, [&] {
    return cl::Buffer(session_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, std::max<std::size_t>(bytes, 4),
                      const_cast<void*>(data));
  });
}

void OpenClBackend::setTarget(const TargetModel& model) {
  const PointCloud& target = modelPoints(model);
  if (target.size() >= std::size_t(std::numeric_limits<int>::max()) - kTargetBlock)
    throw std::invalid_argument("fpps: target cloud too large for 32-bit indices");
  initialize();
  bounds_.setTarget(target);
  target_ = target;
  brute_x_ = brute_y_ = brute_z_ = cl::Buffer();
  model_grid_ = model.grid;
  grid_.reset();
  plane_normals_ = cl::Buffer();
  resetHints();  // they refer to positions in the old target
  if (model.max_squared_distance > 0 && !useGrid(model.max_squared_distance)) prepareBrute();
  plane_ = model.cost == FusedCost::PointToPlane && options_.search == "grid" && fusesPlane();
  if (!plane_) return;
  if (model.normals && model.normals->nxyz.size() != 4 * target.size())
    throw std::invalid_argument("fpps: " + std::to_string(model.normals->nxyz.size() / 4) +
                                " normals for a target of " + std::to_string(target.size()) + " points");
  given_normals_ = model.normals ? model.normals->nxyz : std::vector<float>();
  normal_options_ = model.normal_options;
  estimatePlaneNormals();
}

void OpenClBackend::setSource(const PointCloud& source) {
  if (source.empty()) throw std::invalid_argument("fpps: source cloud is empty");
  initialize();
  bounds_.setSource(source);
  source_ = upload(source.data(), source.size() * 4 * sizeof(float), "source cloud");
  n_source_ = source.size();
  items_ = task_ ? 1 : (n_source_ + rows_ - 1) / rows_;
  partials_host_.assign(items_ * FPPS_PLANE_SLOTS, 0);  // room for either method's sums
  ocl::guarded("allocating result buffers", [&] {
    partials_ = cl::Buffer(session_->context, CL_MEM_WRITE_ONLY, partials_host_.size() * sizeof(cl_long));
    best_index_ = cl::Buffer(session_->context, CL_MEM_WRITE_ONLY, n_source_ * sizeof(cl_int));
    best_dist_ = cl::Buffer(session_->context, CL_MEM_WRITE_ONLY, n_source_ * sizeof(cl_float));
    return 0;
  });
  resetHints();
}

void OpenClBackend::resetHints() {
  if (!n_source_) return;
  const std::vector<cl_int> none(n_source_, FPPS_NO_INDEX), no_cache(n_source_ * FPPS_CACHE_INTS, -2);
  ocl::guarded("allocating the hint and match-cache buffers", [&] {
    hints_ = readWrite(session_->context, none);
    cache_i_ = readWrite(session_->context, no_cache);  // -2: the floats are not read until written
    cache_f_ = cl::Buffer(session_->context, CL_MEM_READ_WRITE, n_source_ * FPPS_CACHE_FLOATS * sizeof(cl_float));
    return 0;
  });
}

void OpenClBackend::prepareBrute() {
  if (brute_x_()) return;
  const auto xyz = paddedTarget(target_);
  n_blocks_ = xyz[0].size() / kTargetBlock;
  const std::size_t bytes = xyz[0].size() * sizeof(float);
  brute_x_ = upload(xyz[0].data(), bytes, "target x coordinates");
  brute_y_ = upload(xyz[1].data(), bytes, "target y coordinates");
  brute_z_ = upload(xyz[2].data(), bytes, "target z coordinates");
}

void OpenClBackend::uploadGrid() {
  const TargetGrid& g = *grid_;
  if (g.bytes() > session_->device.max_allocation)
    throw std::length_error("fpps: grid of " + megabytes(double(g.bytes())) + " exceeds the device's buffer limit");
  device_grid_ = ocl::guarded("uploading the target grid", [&] { return toDevice(session_->context, g); });
  resetHints();  // they refer to sorted positions of the old grid
}

bool OpenClBackend::useGrid(double max_squared_distance) {
  if (options_.search != "grid") return false;
  std::string why;
  GridState state = ensureGrid(grid_, model_grid_, target_, max_squared_distance, why);
  if (state == GridState::Rebuilt) try {
      uploadGrid();
    } catch (const std::length_error& e) {
      why = e.what();
      grid_.reset();
      state = GridState::Unusable;
    }
  fallback_reason_ = state == GridState::Unusable ? why + ": brute-force fallback" : "";  // of the latest call
  return state != GridState::Unusable;
}

FixedPointScales OpenClBackend::run(const Eigen::Matrix4f& T, double max_squared_distance, const PlaneScales* plane) {
  if (!n_source_ || target_.empty()) throw std::logic_error("fpps: opencl backend needs a source and a target");
  const auto start = std::chrono::steady_clock::now();
  const FixedPointScales k = bounds_.scales(T, max_squared_distance);
  const bool grid = useGrid(max_squared_distance);
  if (!grid && plane) throw std::logic_error("fpps: point-to-plane runs on the grid kernel only");
  if (!grid) prepareBrute();
  last_search_ = grid ? "grid" : "brute";
  cl::Kernel& kn = grid ? kernel("grid_accumulate.cl", "grid_accumulate") : kernel("nn_accumulate.cl", "nn_accumulate");
  const float limit = floatThreshold(max_squared_distance);
  const PassArgs pass{{row(T, 0), row(T, 1), row(T, 2)},
                      cl_float4{{k.origin.x(), k.origin.y(), k.origin.z(), 0.0f}},
                      plane ? cl_float4{{plane->quadratic, plane->linear, plane->squared, limit}}
                            : cl_float4{{k.linear, k.product, k.squared, limit}},
                      plane ? cl_uint(FPPS_COST_PLANE) : cl_uint(FPPS_COST_MOMENTS),
                      plane ? &plane_normals_ : nullptr,
                      plane ? plane->huber : 0.0f};
  ocl::guarded("running the " + last_search_ + " kernel", [&] {
    ocl::KernelArgs args(kn);
    if (grid)
      bindGridAccumulate(args, pass, *grid_, device_grid_);
    else
      bindNnAccumulate(args, pass, n_blocks_);
    const std::size_t global = (items_ + work_group_ - 1) / work_group_ * work_group_;
    cl::Event done;
    session_->queue.enqueueNDRangeKernel(kn, cl::NullRange, cl::NDRange(global), cl::NDRange(work_group_), nullptr,
                                         &done);
    const std::size_t slots = plane ? FPPS_PLANE_SLOTS : kMomentSlots;
    session_->queue.enqueueReadBuffer(partials_, CL_TRUE, 0, items_ * slots * sizeof(cl_long), partials_host_.data());
    kernel_ms_ = 1e-6 * double(done.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                               done.getProfilingInfo<CL_PROFILING_COMMAND_START>());
    return 0;
  });
  call_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!options_.binary.empty() && !plane)  // an xclbin of the HLS kernel refuses a target over its on-chip copy
    for (std::size_t item = 0; item < items_; ++item)
      checkOnChipCapacity(partials_host_[item * kMomentSlots], target_.size());
  return k;
}

bool OpenClBackend::accumulate(const Pass& pass, PassSums& sums) {
  if (pass.cost == FusedCost::PointToPlane) return accumulatePlane(pass, sums.plane);
  if (pass.cost != FusedCost::Moments) return false;
  const FixedPointScales k = run(pass.T, pass.max_squared_distance);
  FixedPointSums fixed{};
  for (std::size_t item = 0; item < items_; ++item)  // integer sums: any order gives the same result
    for (int s = 0; s < kMomentSlots; ++s) fixed[s] += partials_host_[item * kMomentSlots + s];
  sums.moments = toMoments(fixed, k);
  return true;
}

Correspondences OpenClBackend::correspondences(const Eigen::Matrix4f& T, double max_squared_distance) {
  run(T, max_squared_distance);
  std::vector<int> index(n_source_);
  std::vector<float> dist(n_source_);
  ocl::guarded("reading correspondences", [&] {
    session_->queue.enqueueReadBuffer(best_index_, CL_TRUE, 0, n_source_ * sizeof(cl_int), index.data());
    session_->queue.enqueueReadBuffer(best_dist_, CL_TRUE, 0, n_source_ * sizeof(cl_float), dist.data());
    return 0;
  });
  return inlierCorrespondences(index, dist, target_.size(), floatThreshold(max_squared_distance));
}

void OpenClBackend::estimatePlaneNormals() {
  const std::size_t n = target_.size(), bytes = 4 * n * sizeof(float);
  // The k nearest points' normals come from the host's search, as the host
  // adapter's do: the same bits on every backend.
  if (given_normals_.empty() && normal_options_.neighbors > 0)
    given_normals_ = estimateNormals(target_, normal_options_).nxyz;
  if (!given_normals_.empty()) {
    plane_normals_ = upload(given_normals_.data(), bytes, "target normals");
    return;
  }
  // The host's NormalField grid (the same sums): the search grid, already on
  // the device, where it is that very grid.
  const bool shared = grid_ && sameGrid(*grid_, normal_options_.radius, kNormalGridReach);
  const TargetGrid own = shared ? TargetGrid{} : buildNormalGrid(target_, normal_options_);
  const TargetGrid& g = shared ? *grid_ : own;
  if (g.bytes() > session_->device.max_allocation)
    throw std::length_error("fpps: normal grid of " + megabytes(double(g.bytes())) +
                            " exceeds the device's buffer limit");
  cl::Kernel& kn = kernel("normals.cl", "estimate_normals");
  ocl::guarded("estimating target normals", [&] {
    const cl::Context& c = session_->context;
    plane_normals_ = cl::Buffer(c, CL_MEM_READ_WRITE, bytes);
    ocl::KernelArgs args(kn);  // estimate_normals' signature, in order
    args << cl_uint(n);
    const DeviceGrid on_device = shared ? device_grid_ : toDevice(c, g);  // alive until the kernel has run
    bindGrid(args, g, kNormalGridReach, on_device);
    const Eigen::Vector3f& v = normal_options_.viewpoint;
    args << cl_float2{{float(normal_options_.radius * normal_options_.radius), float(normal_options_.min_neighbors)}}
         << cl_float4{{v.x(), v.y(), v.z(), 0.0f}} << plane_normals_;
    const std::size_t global = task_ ? 1 : (n + work_group_ - 1) / work_group_ * work_group_;
    session_->queue.enqueueNDRangeKernel(kn, cl::NullRange, cl::NDRange(global), cl::NDRange(work_group_));
    session_->queue.finish();
    return 0;
  });
}

bool OpenClBackend::fusesPlane() const {
  if (!options_.fused_plane.empty()) return options_.fused_plane == "on";
  return !session_->device.is_cpu();  // docs/performance.md: on demand on the host is faster there
}

bool OpenClBackend::accumulatePlane(const Pass& pass, PlaneSums& sums) {
  if (!plane_ || !useGrid(pass.max_squared_distance)) return false;  // the caller sums on the host
  run(pass.T, pass.max_squared_distance, &pass.plane);
  sums.fill(0);
  for (std::size_t item = 0; item < items_; ++item)  // integer sums: any order gives the same result
    for (int s = 0; s < FPPS_PLANE_SLOTS; ++s) sums[std::size_t(s)] += partials_host_[item * FPPS_PLANE_SLOTS + s];
  return true;
}

Normals OpenClBackend::targetNormals() {
  Normals out;
  if (!plane_) return out;
  out.nxyz.resize(4 * target_.size());
  ocl::guarded("reading target normals", [&] {
    session_->queue.enqueueReadBuffer(plane_normals_, CL_TRUE, 0, out.nxyz.size() * sizeof(float), out.nxyz.data());
    return 0;
  });
  for (std::size_t i = 0; i < target_.size(); ++i) out.valid += out.nxyz[4 * i + 3] > 0;
  return out;
}

}  // namespace fpps
