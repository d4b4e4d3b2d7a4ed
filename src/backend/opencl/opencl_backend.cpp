#include "opencl_backend.h"

#include <chrono>
#include <cstdlib>
#include <limits>

#include "embedded_kernels.h"
#include "fpps/io.h"

namespace fpps {
namespace {

constexpr int kLanes = 16;  // target points per float16 block

std::string kernelDir(const BackendOptions& o) {
  if (!o.kernel_dir.empty()) return o.kernel_dir;
  const char* env = std::getenv("FPPS_KERNEL_DIR");
  return env ? env : "";
}

// The embedded text, or the file from the kernel directory (which is then
// also the include path for fpps_common.h).
std::string kernelSource(const std::string& dir, const std::string& name) {
  return dir.empty() ? embeddedKernel(name) : readFileBytes(dir + "/" + name);
}

std::string megabytes(double bytes) {
  return std::to_string(static_cast<long long>(bytes / (1 << 20))) + " MiB";
}

}  // namespace

OpenClBackend::OpenClBackend(const BackendOptions& options) : options_(options) {
  if (!options_.variant.empty() && options_.variant != "ndrange" && options_.variant != "task")
    throw std::invalid_argument("fpps: unknown OpenCL kernel variant '" + options_.variant + "' (ndrange or task)");
}

std::string OpenClBackend::description() const {
  if (!session_) return "opencl (not initialized)";
  return "opencl on " + session_->device.label() + " (" + (task_ ? "task" : "ndrange") + ", " + std::to_string(rows_) +
         " rows/item, work-group " + std::to_string(work_group_) + ")";
}

void OpenClBackend::initialize() {
  if (session_) return;
  auto session = std::make_unique<ocl::Session>(ocl::selectDevice(options_.device));
  const ocl::Device& d = session->device;
  task_ = options_.variant == "task";
  // CPUs: several rows per work-item amortise each float16 target load and
  // give the vectoriser independent work; GPUs want many light work-items.
  rows_ = task_ ? 1 : options_.rows_per_item ? options_.rows_per_item : (d.is_cpu() ? 8 : 1);
  const std::string dir = kernelDir(options_);
  std::string build = "-cl-std=CL1.2 -DFPPS_ROWS=" + std::to_string(rows_);
  if (task_) build += " -DFPPS_TASK=1";
  if (!dir.empty()) build += " -I \"" + dir + "\"";
  program_ = options_.binary.empty() ? ocl::buildProgram(*session, kernelSource(dir, "nn_accumulate.cl"), build)
                                     : ocl::loadBinaryProgram(*session, options_.binary, build);
  kernel_ = ocl::guarded("creating kernel nn_accumulate", [&] { return cl::Kernel(program_, "nn_accumulate"); });
  const std::size_t kernel_max = ocl::guarded(
      "querying the kernel", [&] { return kernel_.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(d.device); });
  work_group_ = task_ ? 1 : options_.work_group_size ? options_.work_group_size : (d.is_cpu() ? 4 : 64);
  if (work_group_ > kernel_max || work_group_ > d.max_work_group)
    throw ocl::Error("fpps: work-group size " + std::to_string(work_group_) + " exceeds what " + d.label() +
                     " allows for this kernel (" + std::to_string(std::min(kernel_max, d.max_work_group)) + ")");
  session_ = std::move(session);
}

cl::Buffer OpenClBackend::upload(const void* data, std::size_t bytes, const char* what) {
  const ocl::Device& d = session_->device;
  if (bytes > d.max_allocation)
    throw ocl::Error(std::string("fpps: the ") + what + " needs a " + megabytes(double(bytes)) + " buffer; " +
                     d.label() + " allows at most " + megabytes(double(d.max_allocation)) + " per buffer");
  return ocl::guarded(std::string("uploading the ") + what, [&] {
    return cl::Buffer(session_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(data));
  });
}

void OpenClBackend::setTarget(const PointCloud& target) {
  if (target.empty()) throw std::invalid_argument("fpps: target cloud is empty");
  if (target.size() >= std::size_t(std::numeric_limits<int>::max()) - kLanes)
    throw std::invalid_argument("fpps: target cloud too large for 32-bit indices");
  initialize();
  bounds_.setTarget(target);
  // Structure of arrays padded to whole float16 blocks; padding at infinity never wins.
  n_blocks_ = (target.size() + kLanes - 1) / kLanes;
  std::vector<float> xyz[3];
  for (auto& v : xyz) v.assign(n_blocks_ * kLanes, std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < target.size(); ++i)
    for (int k = 0; k < 3; ++k) xyz[k][i] = target.data()[4 * i + k];
  const std::size_t bytes = xyz[0].size() * sizeof(float);
  tx_ = upload(xyz[0].data(), bytes, "target x coordinates");
  ty_ = upload(xyz[1].data(), bytes, "target y coordinates");
  tz_ = upload(xyz[2].data(), bytes, "target z coordinates");
  n_target_ = target.size();
}

void OpenClBackend::setSource(const PointCloud& source) {
  if (source.empty()) throw std::invalid_argument("fpps: source cloud is empty");
  initialize();
  bounds_.setSource(source);
  source_ = upload(source.data(), source.size() * 4 * sizeof(float), "source cloud");
  n_source_ = source.size();
  items_ = task_ ? 1 : (n_source_ + rows_ - 1) / rows_;
  partials_host_.assign(items_ * kMomentSlots, 0);
  ocl::guarded("allocating result buffers", [&] {
    partials_ = cl::Buffer(session_->context, CL_MEM_WRITE_ONLY, partials_host_.size() * sizeof(cl_long));
    best_index_ = cl::Buffer(session_->context, CL_MEM_WRITE_ONLY, n_source_ * sizeof(cl_int));
    best_dist_ = cl::Buffer(session_->context, CL_MEM_WRITE_ONLY, n_source_ * sizeof(cl_float));
    return 0;
  });
}

FixedPointScales OpenClBackend::run(const Eigen::Matrix4f& T, double max_squared_distance) {
  if (!n_source_ || !n_target_) throw std::logic_error("fpps: opencl backend needs a source and a target");
  const auto start = std::chrono::steady_clock::now();
  const FixedPointScales k = bounds_.scales(T, max_squared_distance);
  const auto row = [&](int r) { return cl_float4{{T(r, 0), T(r, 1), T(r, 2), T(r, 3)}}; };
  const cl_float4 origin{{k.origin.x(), k.origin.y(), k.origin.z(), 0.0f}};
  const cl_float4 scales{{k.linear, k.product, k.squared, floatThreshold(max_squared_distance)}};
  ocl::guarded("running nn_accumulate", [&] {
    int a = 0;
    kernel_.setArg(a++, source_);
    kernel_.setArg(a++, cl_uint(n_source_));
    kernel_.setArg(a++, tx_);
    kernel_.setArg(a++, ty_);
    kernel_.setArg(a++, tz_);
    kernel_.setArg(a++, cl_uint(n_blocks_));
    for (int r = 0; r < 3; ++r) kernel_.setArg(a++, row(r));
    kernel_.setArg(a++, origin);
    kernel_.setArg(a++, scales);
    kernel_.setArg(a++, partials_);
    kernel_.setArg(a++, best_index_);
    kernel_.setArg(a++, best_dist_);
    const std::size_t global = (items_ + work_group_ - 1) / work_group_ * work_group_;
    cl::Event done;
    session_->queue.enqueueNDRangeKernel(kernel_, cl::NullRange, cl::NDRange(global), cl::NDRange(work_group_), nullptr,
                                         &done);
    session_->queue.enqueueReadBuffer(partials_, CL_TRUE, 0, partials_host_.size() * sizeof(cl_long),
                                      partials_host_.data());
    kernel_ms_ = 1e-6 * double(done.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                               done.getProfilingInfo<CL_PROFILING_COMMAND_START>());
    return 0;
  });
  call_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return k;
}

Moments OpenClBackend::accumulate(const Eigen::Matrix4f& T, double max_squared_distance) {
  const FixedPointScales k = run(T, max_squared_distance);
  FixedPointSums sums{};
  for (std::size_t item = 0; item < items_; ++item)  // integer sums: any order gives the same result
    for (int s = 0; s < kMomentSlots; ++s) sums[s] += partials_host_[item * kMomentSlots + s];
  return toMoments(sums, k);
}

Correspondences OpenClBackend::correspondences(const Eigen::Matrix4f& T, double max_squared_distance) {
  run(T, max_squared_distance);
  std::vector<cl_int> index(n_source_);
  std::vector<cl_float> dist(n_source_);
  ocl::guarded("reading correspondences", [&] {
    session_->queue.enqueueReadBuffer(best_index_, CL_TRUE, 0, n_source_ * sizeof(cl_int), index.data());
    session_->queue.enqueueReadBuffer(best_dist_, CL_TRUE, 0, n_source_ * sizeof(cl_float), dist.data());
    return 0;
  });
  const float limit = floatThreshold(max_squared_distance);
  Correspondences out;
  for (std::size_t i = 0; i < n_source_; ++i)
    if (index[i] >= 0 && std::size_t(index[i]) < n_target_ && dist[i] <= limit)
      out.push_back({std::uint32_t(i), std::uint32_t(index[i]), dist[i]});
  return out;
}

}  // namespace fpps
