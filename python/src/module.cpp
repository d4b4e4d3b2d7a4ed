// fpps's Python module (_fpps): NumPy arrays in, NumPy arrays out, the GIL
// released while ICP runs. The Pythonic surface (keyword defaults,
// docstrings) is in fpps/__init__.py; this file only converts.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>

#include "fpps/backend.h"
#include "fpps/evaluation.h"
#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/localizer.h"
#include "fpps/map_tiles.h"
#include "fpps/odometry.h"
#include "fpps/sampling.h"
#include "fpps/sequence.h"
#include "fpps/version.h"
#ifdef FPPS_HAVE_OPENCL
#include "fpps/opencl_devices.h"
#endif

namespace py = pybind11;

namespace fpps::python {
namespace {

// How many arrays toCloud had NumPy convert (not float32 C-contiguous): the
// tests read it to see that such arrays are taken as they are.
std::size_t numpy_conversions = 0;

// An (N, 3) or (N, 4) float32/float64 array. float32 C-contiguous arrays are
// read in place; anything else is converted by NumPy first.
PointCloud toCloud(const py::handle& obj, const char* what) {
  py::array a = py::array::ensure(obj);
  if (!a)
    throw std::invalid_argument(std::string("fpps: ") + what + " must be a NumPy array of shape (N, 3) or (N, 4)");
  if (a.ndim() != 2 || (a.shape(1) != 3 && a.shape(1) != 4))
    throw std::invalid_argument(std::string("fpps: ") + what + " must have shape (N, 3) or (N, 4), got " +
                                std::string(py::str(a.attr("shape"))));
  const py::dtype dt = a.dtype();
  if (!dt.is(py::dtype::of<float>()) && !dt.is(py::dtype::of<double>()))
    throw std::invalid_argument(std::string("fpps: ") + what + " must be float32 or float64, got " +
                                std::string(py::str(dt)));
  using F32 = py::array_t<float, py::array::c_style | py::array::forcecast>;
  const F32 f = F32::ensure(a);  // the same object when already float32 and C-contiguous
  if (f.ptr() != a.ptr()) ++numpy_conversions;
  return PointCloud::fromBuffer(f.data(), std::size_t(f.shape(0)), std::size_t(f.shape(1)));
}

py::array_t<float> toArray(const PointCloud& c) {
  py::array_t<float> out({py::ssize_t(c.size()), py::ssize_t(3)});
  auto m = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < c.size(); ++i)
    for (int a = 0; a < 3; ++a) m(py::ssize_t(i), a) = c.data()[4 * i + std::size_t(a)];
  return out;
}

py::array_t<double> toArray(const Eigen::Matrix4d& T) {
  py::array_t<double> out({4, 4});
  auto m = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = T(r, c);
  return out;
}

// An estimate's 6 x 6 covariance, or None where there is none (covariance.h).
py::object toArray(const EstimateCovariance& c) {
  if (!c.valid) return py::none();
  py::array_t<double> out({6, 6});
  auto m = out.mutable_unchecked<2>();
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < 6; ++k) m(r, k) = c.matrix(r, k);
  return std::move(out);
}

Eigen::Matrix4d toMatrix(const py::handle& obj, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw std::invalid_argument(std::string("fpps: ") + what + " must be a 4 x 4 matrix");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = a.at(r, c);
  return T;
}

py::array_t<double> toArray(const Trajectory& poses) {
  py::array_t<double> out({py::ssize_t(poses.size()), py::ssize_t(4), py::ssize_t(4)});
  auto m = out.mutable_unchecked<3>();
  for (std::size_t i = 0; i < poses.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(py::ssize_t(i), r, c) = poses[i](r, c);
  return out;
}

Trajectory toTrajectory(const py::handle& obj, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4)
    throw std::invalid_argument(std::string("fpps: ") + what + " must be an array of shape (N, 4, 4)");
  Trajectory t(std::size_t(a.shape(0)));
  for (std::size_t i = 0; i < t.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) t[i](r, c) = a.at(py::ssize_t(i), r, c);
  return t;
}

using Settings = IcpSettings;  // fpps.Settings: its defaults are the Python ones

class Icp;

struct Result {
  Eigen::Matrix4d transformation;
  bool converged;
  int iterations;
  std::string stop_reason;
  double rmse, time_ms;
  // PCL's fitness score is a nearest-neighbour pass without a distance limit
  // (a k-d tree over the whole target): computed when read.
  std::shared_ptr<Icp> owner;
  std::uint64_t generation;
  std::optional<double> fitness;
  EstimateCovariance covariance;  // of the transformation (covariance.h)
};

// ICP with a kept target; settings fixed at construction.
class Icp : public std::enable_shared_from_this<Icp> {
 public:
  Icp(const std::optional<std::string>& backend, const Settings& s, const BackendOptions& o)
      : icp_(backend ? *backend : defaultBackendName(), o), max_distance_(s.max_correspondence_distance) {
    icp_.setSettings(s);
  }
  void setTarget(const py::handle& target) {
    PointCloud c = toCloud(target, "target");
    py::gil_scoped_release release;
    icp_.setInputTarget(std::move(c));
    have_target_ = true;
    ++generation_;
  }
  Result align(const py::handle& source, const py::handle& init) {
    if (!have_target_) throw std::invalid_argument("fpps: no target set (call set_target first)");
    PointCloud c = toCloud(source, "source");
    const Eigen::Matrix4f guess = init.is_none() ? Eigen::Matrix4f(Eigen::Matrix4f::Identity())
                                                 : Eigen::Matrix4f(toMatrix(init, "init").cast<float>());
    py::gil_scoped_release release;
    icp_.setInputSource(std::move(c));
    icp_.setTransformationMatrix(guess);
    const auto start = std::chrono::steady_clock::now();
    const Eigen::Matrix4f T = icp_.align();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return {T.cast<double>(),
            icp_.hasConverged(),
            icp_.getIterations(),
            stopReasonKey(icp_.getStopReason()),
            std::sqrt(icp_.getFitnessScore(max_distance_ * max_distance_)),
            ms,
            shared_from_this(),
            ++generation_,
            std::nullopt,
            icp_.getCovariance()};
  }
  double fitness(Result& r) {
    if (r.fitness) return *r.fitness;
    if (r.generation != generation_)
      throw std::runtime_error(
          "fpps: this result's fitness is no longer available: read result.fitness before the next align or "
          "set_target on the same IterativeClosestPoint");
    py::gil_scoped_release release;
    r.fitness = icp_.getFitnessScore();
    return *r.fitness;
  }
  std::string backend() { return icp_.backend().name(); }
  std::string description() { return icp_.backend().description(); }
  IterativeClosestPoint& engine() { return icp_; }

 private:
  IterativeClosestPoint icp_;
  double max_distance_;
  bool have_target_ = false;
  std::uint64_t generation_ = 0;
};

// Odometry owns its ICP (C++'s borrows one).
class PyOdometry {
 public:
  PyOdometry(const std::optional<std::string>& backend, const Settings& s, const BackendOptions& b,
             const OdometryOptions& o)
      : icp_(backend, s, b), odometry_(icp_.engine(), o) {}
  py::array_t<double> registerFrame(const py::handle& points, const std::optional<std::vector<float>>& times,
                                    const py::handle& prior_motion, std::optional<double> stamp) {
    PointCloud c = toCloud(points, "points");
    std::optional<Pose> prior;
    if (!prior_motion.is_none()) prior = toMatrix(prior_motion, "prior");
    const std::vector<float> t = times.value_or(std::vector<float>{});
    if (times && t.size() != c.size())
      throw py::value_error("fpps: times must hold one capture time per point (" + std::to_string(t.size()) + " for " +
                            std::to_string(c.size()) + " points)");
    Pose p;
    {
      py::gil_scoped_release release;
      p = odometry_.registerFrame(c, t, prior, stamp);
    }
    return toArray(p);
  }
  py::array_t<double> poses() const { return toArray(odometry_.poses()); }
  std::vector<double> latencies() const {
    std::vector<double> v;
    for (const auto& f : odometry_.frames()) v.push_back(f.latency_ms);
    return v;
  }
  std::size_t mapPoints() const { return odometry_.localMap().size(); }
  std::vector<std::size_t> unregistered() const {
    std::vector<std::size_t> v;
    for (const auto& f : odometry_.frames())
      if (!f.registered) v.push_back(f.frame);
    return v;
  }

 private:
  Icp icp_;
  Odometry odometry_;
};

// Localizer owns its ICP too; the map is read once, kept as the target, or
// (a str: a tile directory) read tile by tile about the vehicle.
Localizer makeLocalizer(IterativeClosestPoint& icp, const py::handle& map, const Pose& initial,
                        const LocalizerOptions& o) {
  if (py::isinstance<py::str>(map))
    return Localizer(icp, std::make_shared<const TileDirectory>(map.cast<std::string>()), initial, o);
  return Localizer(icp, std::make_shared<const PointCloud>(toCloud(map, "map")), initial, o);
}

class PyLocalizer {
 public:
  PyLocalizer(const py::handle& map, const py::handle& initial, const std::optional<std::string>& backend,
              const Settings& s, const BackendOptions& b, const LocalizerOptions& o)
      : icp_(backend, s, b), localizer_(makeLocalizer(icp_.engine(), map, toMatrix(initial, "initial"), o)) {}
  py::dict localize(const py::handle& points, const py::handle& prior_motion) {
    PointCloud c = toCloud(points, "points");
    std::optional<Pose> prior;
    if (!prior_motion.is_none()) prior = toMatrix(prior_motion, "prior");
    LocalizedFrame f;
    {
      py::gil_scoped_release release;
      f = localizer_.localize(c, prior);
    }
    py::dict d;
    d["lost"] = f.lost;
    d["recovered"] = f.recovered;
    d["pose"] = toArray(f.pose);
    d["inlier_share"] = f.inlier_share;
    d["rmse"] = f.rmse;
    d["iterations"] = f.iterations;
    d["latency_ms"] = f.latency_ms;
    d["map_points"] = f.map_points;
    d["tiles_ms"] = f.tiles_ms;
    d["covariance"] = f.lost ? py::none() : toArray(f.covariance);
    return d;
  }
  std::size_t mapPoints() const { return localizer_.mapPoints(); }
  std::size_t tileLoads() const { return localizer_.tiles() ? localizer_.tiles()->loads() : 0; }
  std::size_t tileDrops() const { return localizer_.tiles() ? localizer_.tiles()->drops() : 0; }

 private:
  Icp icp_;
  Localizer localizer_;
};

}  // namespace
}  // namespace fpps::python

PYBIND11_MODULE(_fpps, m) {
  using namespace fpps;
  using namespace fpps::python;
  m.doc() = "fpps's compiled core; use the fpps package.";
  m.attr("__version__") = version();
  py::register_exception<IoError>(m, "IoError", PyExc_OSError);

  py::class_<Settings>(m, "Settings")
      .def(py::init<>())
      .def_static("odometry", &Settings::odometry)
      .def_readwrite("max_correspondence_distance", &Settings::max_correspondence_distance)
      .def_readwrite("max_iterations", &Settings::max_iterations)
      .def_readwrite("transformation_epsilon", &Settings::transformation_epsilon)
      .def_property(
          "method", [](const Settings& s) { return methodName(s.method); },
          [](Settings& s, const std::string& name) { s.method = methodNamed(name); })
      .def_property(
          "normal_radius", [](const Settings& s) { return s.normals.radius; },
          [](Settings& s, double r) { s.normals.radius = r; })
      .def_property(
          "normal_neighbors", [](const Settings& s) { return s.normals.neighbors; },
          [](Settings& s, int k) { s.normals.neighbors = k; })
      .def_property(
          "gicp_neighbors", [](const Settings& s) { return s.gicp.neighbors; },
          [](Settings& s, int k) { s.gicp.neighbors = k; })
      .def_readwrite("huber", &Settings::huber)
      .def_readwrite("anderson", &Settings::anderson)
      .def_readwrite("stop_alternating", &Settings::stop_alternating);
  m.attr("METHODS") = methodNames();
  py::class_<BackendOptions>(m, "BackendOptions")
      .def(py::init<>())
      .def_readwrite("device", &BackendOptions::device)
      .def_readwrite("search", &BackendOptions::search)
      .def_readwrite("variant", &BackendOptions::variant)
      .def_readwrite("threads", &BackendOptions::threads)
      .def_readwrite("binary", &BackendOptions::binary)
      .def_readwrite("kernel_dir", &BackendOptions::kernel_dir)
      .def_readwrite("work_group_size", &BackendOptions::work_group_size);
  py::class_<LocalMapOptions>(m, "LocalMapOptions")
      .def(py::init<>())
      .def_readwrite("voxel_size", &LocalMapOptions::voxel_size)
      .def_readwrite("points_per_voxel", &LocalMapOptions::points_per_voxel)
      .def_readwrite("radius", &LocalMapOptions::radius);
  py::class_<OdometryOptions>(m, "OdometryOptions")
      .def(py::init<>())
      .def_readwrite("sample", &OdometryOptions::sample)
      .def_readwrite("source_voxel", &OdometryOptions::source_voxel)
      .def_readwrite("constant_velocity", &OdometryOptions::constant_velocity)
      .def_readwrite("deskew", &OdometryOptions::deskew)
      .def_property(
          "local_map", [](const OdometryOptions& o) { return o.map == MapMode::Local; },
          [](OdometryOptions& o, bool local) { o.map = local ? MapMode::Local : MapMode::Frame; })
      .def_readwrite("map", &OdometryOptions::local_map)
      .def_readwrite("map_voxel", &OdometryOptions::map_voxel)
      .def_readwrite("with_last_scan", &OdometryOptions::with_last_scan)
      .def_readwrite("adaptive_threshold", &OdometryOptions::adaptive_threshold);

  py::class_<Result>(m, "Result")
      .def_property_readonly("transformation", [](const Result& r) { return toArray(r.transformation); })
      .def_readonly("converged", &Result::converged)
      .def_readonly("iterations", &Result::iterations)
      .def_readonly("stop_reason", &Result::stop_reason)
      .def_property_readonly("fitness", [](Result& r) { return r.owner->fitness(r); })
      .def_readonly("rmse", &Result::rmse)
      .def_readonly("time_ms", &Result::time_ms)
      .def_property_readonly("covariance", [](const Result& r) { return toArray(r.covariance); })
      .def_property_readonly("weakest_translation",
                             [](const Result& r) -> py::object {
                               if (!r.covariance.valid || !r.covariance.matrix.allFinite()) return py::none();
                               const Eigen::Vector3d w = r.covariance.weakestTranslation();
                               py::array_t<double> a(3);
                               for (int i = 0; i < 3; ++i) a.mutable_at(i) = w(i);
                               return std::move(a);
                             })
      .def("__repr__", [](const Result& r) {
        return "fpps.Result(converged=" + std::string(r.converged ? "True" : "False") +
               ", iterations=" + std::to_string(r.iterations) + ", stop_reason='" + r.stop_reason +
               "', rmse=" + std::to_string(r.rmse) + ", time_ms=" + std::to_string(r.time_ms) + ")";
      });

  py::class_<Icp, std::shared_ptr<Icp>>(m, "IterativeClosestPoint")
      .def(py::init<std::optional<std::string>, Settings, BackendOptions>())
      .def("set_target", &Icp::setTarget)
      .def("align", &Icp::align, py::arg("source"), py::arg("init") = py::none())
      .def_property_readonly("backend", &Icp::backend)
      .def_property_readonly("description", &Icp::description);

  py::class_<PyOdometry>(m, "Odometry")
      .def(py::init<std::optional<std::string>, Settings, BackendOptions, OdometryOptions>())
      .def("register", &PyOdometry::registerFrame, py::arg("points"), py::arg("times") = py::none(),
           py::arg("prior") = py::none(), py::arg("stamp") = py::none())
      .def_property_readonly("unregistered", &PyOdometry::unregistered)
      .def_property_readonly("poses", &PyOdometry::poses)
      .def_property_readonly("latencies_ms", &PyOdometry::latencies)
      .def_property_readonly("map_points", &PyOdometry::mapPoints);

  py::class_<LocalizerOptions>(m, "LocalizerOptions")
      .def(py::init<>())
      .def_readwrite("sample", &LocalizerOptions::sample)
      .def_readwrite("source_voxel", &LocalizerOptions::source_voxel)
      .def_readwrite("constant_velocity", &LocalizerOptions::constant_velocity)
      .def_readwrite("min_inlier_share", &LocalizerOptions::min_inlier_share)
      .def_readwrite("max_rmse", &LocalizerOptions::max_rmse)
      .def_readwrite("tile_range", &LocalizerOptions::tile_range)
      .def_readwrite("lookahead_frames", &LocalizerOptions::lookahead_frames);
  py::class_<PyLocalizer>(m, "Localizer")
      .def(py::init<py::handle, py::handle, std::optional<std::string>, Settings, BackendOptions, LocalizerOptions>())
      .def("localize", &PyLocalizer::localize, py::arg("points"), py::arg("prior") = py::none())
      .def_property_readonly("map_points", &PyLocalizer::mapPoints)
      .def_property_readonly("tile_loads", &PyLocalizer::tileLoads)
      .def_property_readonly("tile_drops", &PyLocalizer::tileDrops);

  m.def("read_cloud", [](const std::string& path) {
    PointCloud c;
    {
      py::gil_scoped_release release;
      c = readCloud(path);
    }
    return toArray(c);
  });
  py::class_<Sequence>(m, "Sequence")
      .def_readonly("name", &Sequence::name)
      .def_readonly("scans", &Sequence::scans)
      .def_readonly("times", &Sequence::times)
      .def_readonly("ground_truth_warning", &Sequence::ground_truth_warning)
      .def_property_readonly("velo_to_cam", [](const Sequence& s) { return toArray(Eigen::Matrix4d(s.velo_to_cam)); })
      .def_property_readonly("ground_truth", [](const Sequence& s) -> py::object {
        if (!s.ground_truth) return py::none();
        return toArray(*s.ground_truth);
      });
  m.def(
      "read_sequence",
      [](const std::string& dir, bool velodyne_poses) {
        SequenceOptions o;
        o.velodyne_poses = velodyne_poses;
        return readSequence(dir, o);
      },
      py::arg("dir"), py::arg("velodyne_poses") = false);
  m.def("find_sequences", &findSequences);
  m.def("to_camera_poses", [](const py::handle& velodyne, const py::handle& velo_to_cam, const py::handle& first) {
    return toArray(
        toCameraPoses(toTrajectory(velodyne, "poses"), toMatrix(velo_to_cam, "velo_to_cam"), toMatrix(first, "first")));
  });
  m.def("evaluate", [](const py::handle& estimate, const py::handle& ground_truth) {
    const Trajectory e = toTrajectory(estimate, "poses"), g = toTrajectory(ground_truth, "ground_truth");
    if (e.size() != g.size() || e.size() < 2)
      throw std::invalid_argument("fpps: evaluate needs two trajectories of the same length (at least 2 poses)");
    const KittiMetric k = kittiOdometryError(e, g, defaultSegmentLengths(g));
    py::dict d;
    d["segments"] = k.segments;
    d["translation_percent"] = k.segments ? py::cast(k.translation_percent) : py::none();
    d["rotation_deg_per_m"] = k.segments ? py::cast(k.rotation_deg_per_m) : py::none();
    d["segment_lengths_m"] = k.lengths;
    d["ate_m"] = absoluteTrajectoryError(e, g);
    return d;
  });
  m.def("random_sample", [](const py::handle& points, std::size_t n, std::uint64_t seed) {
    return toArray(randomSample(finitePoints(toCloud(points, "points")), n, seed));
  });
  m.def("_numpy_conversions", [] { return numpy_conversions; });  // for the tests
  m.def("backends", &availableBackends);
  m.def("default_backend", &defaultBackendName);
  m.def("devices", []() -> std::string {
#ifdef FPPS_HAVE_OPENCL
    return describeOpenClDevices();
#else
    return "fpps was built without the OpenCL backend";
#endif
  });
}
