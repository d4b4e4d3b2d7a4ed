// The OpenCL backend against the FLANN reference, on PoCL in CI (never
// skipped: no OpenCL device is a failure).
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <random>

#include "backend/opencl/cl_runtime.h"
#include "backend/opencl/opencl_backend.h"
#include "fpps/icp.h"
#include "fpps/io.h"
#include "fpps/normals.h"
#include "fpps/opencl_devices.h"
#include "fpps/sampling.h"
#include "fpps/synthetic.h"
#include "test_data.h"

namespace fpps {
namespace {

using test::randomCloud;

BackendOptions variant(const std::string& v, std::size_t wg = 0, std::size_t rows = 0, const std::string& search = "") {
  BackendOptions o;
  o.variant = v;
  o.search = search;
  o.work_group_size = wg;
  o.rows_per_item = rows;
  o.fused_plane = "on";  // the device's point-to-plane pass, on PoCL too
  return o;
}

// The same correspondences, target for target (ties go to the lowest index
// on every backend), and at least `min_matches` of them.
void expectSameCorrespondences(Backend& a, Backend& b, const Eigen::Matrix4f& T, double max_sq,
                               std::size_t min_matches = 1) {
  const Correspondences ca = a.correspondences(T, max_sq), cb = b.correspondences(T, max_sq);
  ASSERT_EQ(ca.size(), cb.size());
  ASSERT_GE(ca.size(), min_matches) << "too few matches to compare anything";
  for (std::size_t i = 0; i < ca.size(); ++i) {
    ASSERT_EQ(ca[i].source_index, cb[i].source_index);
    ASSERT_EQ(ca[i].squared_distance, cb[i].squared_distance) << "source " << ca[i].source_index;
    ASSERT_EQ(ca[i].target_index, cb[i].target_index) << "source " << ca[i].source_index;
  }
}

// Sources that T moves to within `jitter` of targets (one in `every`), and
// random ones: every radius has matches, and misses.
PointCloud nearAndFar(const PointCloud& target, const Eigen::Matrix4f& T, std::size_t every, float jitter,
                      const PointCloud& random) {
  PointCloud source = transformed(test::nearTargets(target, target.size() / every, every, jitter, 11), T.inverse());
  for (std::size_t i = 0; i < random.size(); ++i) source.push_back(random.point(i));
  return source;
}

struct Pair {
  PointCloud source, target;
  Eigen::Matrix4f T;
};

Pair kittiPair() {
  return {randomSample(readCloud(test::kittiScan("07", 1)), 4096, 1), readCloud(test::kittiScan("07", 0)),
          rigidMotion(0.004, 0, 0, {0.1, 0, 0})};
}

TEST(OpenCl, ADeviceIsPresentAndUsable) {
  const auto devices = ocl::listDevices();
  ASSERT_FALSE(devices.empty()) << "no OpenCL device: CI installs PoCL (pocl-opencl-icd)";
  EXPECT_NE(describeOpenClDevices().find("runs fpps kernels: yes"), std::string::npos) << describeOpenClDevices();
}

// Every search and kernel structure, on uniform and clustered clouds, for
// radii below and above the point spacing (and none at all).
TEST(OpenCl, CorrespondencesEqualFlannOnRandomAndClusteredClouds) {
  PointCloud clustered = randomCloud(2000, 0.2f, 3);
  const PointCloud spread = randomCloud(2000, 5, 4);
  for (std::size_t i = 0; i < spread.size(); ++i) clustered.push_back(spread.point(i));
  const Eigen::Matrix4f T = rigidMotion(0.1, 0.2, 0.3, {0.1, 0, 0});
  for (const PointCloud& target : {randomCloud(5000, 5, 1), clustered}) {
    const PointCloud source = nearAndFar(target, T, 10, 0.003f, randomCloud(777, 5, 2));
    auto flann = makeBackend("flann");
    flann->setTarget(target);
    flann->setSource(source);
    for (const auto& o : {variant("ndrange", 0, 0, "grid"), variant("task", 0, 0, "grid"),
                          variant("ndrange", 0, 0, "brute"), variant("task", 0, 0, "brute")}) {
      OpenClBackend cl(o);
      cl.setTarget(target);
      cl.setSource(source);
      for (double r : {0.0001, 0.0025, 0.09, 4.0, 1e300}) {
        SCOPED_TRACE(o.search + "/" + o.variant + " r^2=" + std::to_string(r));
        expectSameCorrespondences(cl, *flann, T, r, 400);
      }
      EXPECT_EQ(cl.lastSearch(), "brute") << "no finite distance: brute force";
    }
  }
}

// Sparse boxes far over the dense table's limit: the hashed grid, on real matches.
TEST(OpenCl, HashedGridEqualsFlannWithManyMatches) {
  const PointCloud target = randomCloud(3000, 1000, 5);  // 2 km box, r = 0.5 m
  const Eigen::Matrix4f T = rigidMotion(0.0001, 0, 0, {0.05, 0, 0});
  const PointCloud source = nearAndFar(target, T, 6, 0.3f, randomCloud(100, 1000, 6));
  auto flann = makeBackend("flann");
  flann->setTarget(target);
  flann->setSource(source);
  for (const char* v : {"ndrange", "task"}) {
    SCOPED_TRACE(v);
    OpenClBackend cl(variant(v, 0, 0, "grid"));
    cl.setTarget(target);
    cl.setSource(source);
    expectSameCorrespondences(cl, *flann, T, 0.25, 400);
    EXPECT_NE(cl.description().find("hashed"), std::string::npos) << cl.description();
    EXPECT_EQ(cl.lastSearch(), "grid");
  }
}

TEST(OpenCl, CorrespondencesEqualFlannOnBunnyAndKitti) {
  const std::string a = test::dataDir() + "/pcl/bun0.pcd";
  FPPS_REQUIRE_FILE(a);
  FPPS_REQUIRE_FILE(test::kittiScan("07", 1));
  const Pair bunny{readCloud(test::dataDir() + "/pcl/bun4.pcd"), readCloud(a), Eigen::Matrix4f::Identity()};
  Pair at_rest = kittiPair();  // ICP's first step: no motion, where equidistant targets occur
  at_rest.T.setIdentity();
  for (const Pair& p : {bunny, kittiPair(), at_rest}) {
    auto flann = makeBackend("flann");
    flann->setTarget(p.target);
    flann->setSource(p.source);
    for (const char* search : {"grid", "brute"}) {
      OpenClBackend cl(variant("", 0, 0, search));
      cl.setTarget(p.target);
      cl.setSource(p.source);
      for (double r : {0.25, 1.0, 4.0}) expectSameCorrespondences(cl, *flann, p.T, r, p.source.size() / 2);
      EXPECT_EQ(cl.lastSearch(), search);
    }
  }
}

TEST(OpenCl, MomentsAreBitIdenticalAcrossVariantsWorkGroupsRowsAndRuns) {
  const PointCloud target = sampleStreetScene(3000, 2, 1), source = sampleStreetScene(500, 2, 2);
  const Eigen::Matrix4f T = rigidMotion(0.02, 0, 0, {0.2, -0.1, 0});
  auto moments = [&](const BackendOptions& o) {
    OpenClBackend cl(o);
    cl.setTarget(target);
    cl.setSource(source);
    return cl.moments(T, 1.0);
  };
  auto flann = makeBackend("flann");
  flann->setTarget(target);
  flann->setSource(source);
  const Moments ref = flann->moments(T, 1.0);
  for (const auto& o :
       {variant("ndrange"), variant("ndrange", 1, 1), variant("ndrange", 32, 3), variant("ndrange", 4, 16),
        variant("task"), variant("ndrange", 2, 5, "brute"), variant("task", 0, 0, "brute")}) {
    const Moments m = moments(o), again = moments(o);
    EXPECT_EQ(m.count, ref.count);
    EXPECT_EQ(m.sum_source, ref.sum_source);
    EXPECT_EQ(m.sum_target, ref.sum_target);
    EXPECT_EQ(m.sum_target_source, ref.sum_target_source);
    EXPECT_EQ(m.sum_squared_distance, ref.sum_squared_distance);
    EXPECT_EQ(again.sum_target_source, m.sum_target_source);
  }
}

TEST(OpenCl, IcpEqualsFlannOnKitti) {
  FPPS_REQUIRE_FILE(test::kittiScan("07", 1));
  const Pair p = kittiPair();
  Eigen::Matrix4f T[3];
  int iterations[3];
  const char* names[3] = {"flann", "opencl", "opencl"};
  for (int k = 0; k < 3; ++k) {
    IterativeClosestPoint icp(names[k], variant("", 0, 0, k == 2 ? "brute" : "grid"));
    icp.setMaximumIterations(50);
    icp.setMaxCorrespondenceDistance(1.0);
    icp.setTransformationEpsilon(1e-5);
    icp.setInputSource(p.source);
    icp.setInputTarget(p.target);
    T[k] = icp.align();
    iterations[k] = icp.getIterations();
  }
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(iterations[0], iterations[k]);
    EXPECT_LT((T[0].topRightCorner<3, 1>() - T[k].topRightCorner<3, 1>()).norm(), 1e-5);
    const Eigen::Matrix3d dR = (T[0].topLeftCorner<3, 3>().transpose() * T[k].topLeftCorner<3, 3>()).cast<double>();
    EXPECT_LT(Eigen::AngleAxisd(dR).angle() * 180 / M_PI, 1e-4);
  }
  EXPECT_EQ(T[1], T[2]) << "grid and brute force find the same correspondences: identical results";
}

// The normals kernel against the host's NormalField (same arithmetic, same
// order): equal, to the bit where the device rounds division and square root
// correctly (PoCL does).
TEST(OpenCl, NormalsKernelEqualsTheHostReference) {
  FPPS_REQUIRE_FILE(test::kittiScan("07", 0));
  const PointCloud target = readCloud(test::kittiScan("07", 0));
  NormalOptions o;
  const Normals host = estimateNormals(target, o);
  TargetModel model(target);
  model.cost = FusedCost::PointToPlane;  // no normals given: the backend estimates them
  model.normal_options = o;
  OpenClBackend cl(variant(""));
  cl.setTarget(model);
  const Normals device = cl.targetNormals();
  ASSERT_EQ(device.nxyz.size(), host.nxyz.size());
  EXPECT_EQ(device.valid, host.valid);
  std::size_t exact = 0;
  for (std::size_t i = 0; i < host.nxyz.size(); ++i) {
    ASSERT_NEAR(device.nxyz[i], host.nxyz[i], 1e-5f) << "point " << i / 4;
    exact += device.nxyz[i] == host.nxyz[i];
  }
  EXPECT_EQ(exact, host.nxyz.size()) << "PoCL divides and takes square roots correctly rounded";
  EXPECT_GT(host.valid, target.size() * 9 / 10);
  // Both kernel structures.
  OpenClBackend task(variant("task"));
  task.setTarget(model);
  EXPECT_EQ(task.targetNormals().nxyz, device.nxyz);
}

// The fused point-to-plane pass against the host's system built from the
// correspondences with the same normals: the same integer sums.
TEST(OpenCl, FusedPlaneSumsEqualTheHostSystem) {
  const PointCloud target = sampleStreetScene(40000, 3, 1), source = sampleStreetScene(3000, 3, 2);
  const Normals normals = estimateNormals(target, NormalOptions{});
  const Eigen::Matrix4f T = rigidMotion(0.01, 0.002, 0, {0.1, 0.05, 0});
  const double max_sq = 1.0;
  Pass pass;
  pass.T = T;
  pass.max_squared_distance = max_sq;
  pass.cost = FusedCost::PointToPlane;
  pass.plane = PlaneScales::choose(100, max_sq, source.size());
  const PlaneScales& k = pass.plane;
  TargetModel model(target);
  model.cost = FusedCost::PointToPlane;
  model.normals = &normals;
  for (const char* v : {"", "task"}) {
    OpenClBackend cl(variant(v));
    cl.setTarget(model);
    cl.setSource(source);
    PassSums sums;
    ASSERT_TRUE(cl.accumulate(pass, sums));
    const PlaneSums& fused = sums.plane;
    PlaneSums host{};
    for (const Correspondence& c : cl.correspondences(T, max_sq)) {
      const Eigen::Vector3f s = T.topLeftCorner<3, 3>() * source.point(c.source_index) + T.topRightCorner<3, 1>();
      float sm[3];
      const float m[12] = {T(0, 0), T(0, 1), T(0, 2), T(0, 3), T(1, 0), T(1, 1),
                           T(1, 2), T(1, 3), T(2, 0), T(2, 1), T(2, 2), T(2, 3)};
      (void)s;
      const float* p = source.data() + 4 * c.source_index;
      for (int r = 0; r < 3; ++r) sm[r] = m[4 * r] * p[0] + m[4 * r + 1] * p[1] + m[4 * r + 2] * p[2] + m[4 * r + 3];
      addPlane(host, k, sm, target.data() + 4 * c.target_index, normals.nxyz.data() + 4 * c.target_index,
               c.squared_distance);
    }
    EXPECT_EQ(fused, host) << "variant '" << v << "'";
    EXPECT_GT(fused[0], 1000);
  }
  // Brute force has no fused pass: the caller is told to build the system itself.
  OpenClBackend brute(variant("", 0, 0, "brute"));
  brute.setTarget(model);
  brute.setSource(source);
  PassSums none;
  EXPECT_FALSE(brute.accumulate(pass, none));
}

TEST(OpenCl, ErrorPathsNameTheProblem) {
  BackendOptions fused;
  fused.fused_plane = "yes";
  try {
    OpenClBackend{fused};
    FAIL() << "an unknown fused_plane was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fused point-to-plane setting 'yes'"), std::string::npos) << e.what();
  }
  BackendOptions nosuch;
  nosuch.device = "no-such-device-xyz";
  try {
    OpenClBackend(nosuch).initialize();
    FAIL();
  } catch (const ocl::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no OpenCL device matches 'no-such-device-xyz'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("found:"), std::string::npos) << e.what();
  }
  const std::string dir = ::testing::TempDir() + "fpps_broken_kernels";
  std::system(("mkdir -p " + dir).c_str());
  std::ofstream(dir + "/nn_accumulate.cl")
      << "__kernel void nn_accumulate(__global float* x) { x[0] = undeclared_thing; }\n";
  BackendOptions broken;
  broken.kernel_dir = dir;
  broken.search = "brute";
  try {
    OpenClBackend(broken).initialize();
    FAIL();
  } catch (const ocl::Error& e) {
    EXPECT_NE(std::string(e.what()).find("build log"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("undeclared_thing"), std::string::npos) << e.what();
  }
  OpenClBackend cl({});
  EXPECT_THROW(cl.setTarget(PointCloud()), std::invalid_argument);
  EXPECT_THROW(cl.setSource(PointCloud()), std::invalid_argument);
  EXPECT_THROW(OpenClBackend(variant("systolic")), std::invalid_argument);
  EXPECT_THROW(OpenClBackend(variant("", 0, 0, "kdtree")), std::invalid_argument);
  BackendOptions huge_wg;
  huge_wg.work_group_size = 1u << 20;
  EXPECT_THROW(OpenClBackend(huge_wg).initialize(), ocl::Error);
}

TEST(OpenCl, NoPlatformIsAClearError) {
  // An empty vendor directory makes the ICD loader find no platform.
  const std::string cmd = "OCL_ICD_VENDORS=/nonexistent-dir " + std::string(FPPS_CLI_PATH) +
                          " align --backend opencl > /dev/null 2> " + ::testing::TempDir() + "fpps_noplat.err";
  const int status = std::system(cmd.c_str());
  EXPECT_NE(status, 0);
  std::ifstream in(::testing::TempDir() + "fpps_noplat.err");
  const std::string err((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(err.find("no OpenCL platform"), std::string::npos) << err;
}

// Device selection, as a user reaches it: a keyword (cpu, gpu, accelerator),
// any substring of "platform / device" in any case, FPPS_OPENCL_DEVICE when
// the options name none (the options win), and a clear error listing what
// there is. With PoCL only: "cpu" is found, "gpu" and "accelerator" are not.
class EnvVar {  // sets a variable for one scope, then restores it
 public:
  EnvVar(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~EnvVar() { old_ ? setenv(name_, old_->c_str(), 1) : unsetenv(name_); }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(OpenClDevices, KeywordsSubstringsAndClearErrors) {
  EnvVar unset("FPPS_OPENCL_DEVICE", nullptr);
  const auto devices = ocl::listDevices();
  ASSERT_FALSE(devices.empty());
  const ocl::Device cpu = ocl::selectDevice("cpu");
  EXPECT_TRUE(cpu.type & CL_DEVICE_TYPE_CPU) << cpu.label();
  std::string upper = cpu.label();
  for (char& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
  EXPECT_EQ(ocl::selectDevice(upper.substr(upper.size() - 6)).label(), cpu.label()) << "case-insensitive substring";
  bool has_gpu = false, has_accelerator = false;
  for (const auto& d : devices)
    has_gpu |= bool(d.type & CL_DEVICE_TYPE_GPU), has_accelerator |= bool(d.type & CL_DEVICE_TYPE_ACCELERATOR);
  if (!has_gpu) {
    const std::string e = errorOf([] { ocl::selectDevice("gpu"); });
    EXPECT_NE(e.find("no OpenCL device matches 'gpu'"), std::string::npos) << e;
    EXPECT_NE(e.find(cpu.label()), std::string::npos) << "the error lists the devices there are: " << e;
  }
  if (!has_accelerator) {
    EXPECT_NE(errorOf([] { ocl::selectDevice("accelerator"); }).find("matches 'accelerator'"), std::string::npos);
  }
  EXPECT_NE(errorOf([] { ocl::selectDevice("no such device anywhere"); }).find("found:"), std::string::npos);
}

TEST(OpenClDevices, TheEnvironmentChoosesWhereTheOptionsDoNot) {
  const PointCloud target = sampleStreetScene(2000, 1, 1), source = sampleStreetScene(200, 1, 2);
  {
    EnvVar device("FPPS_OPENCL_DEVICE", "no such device anywhere");
    OpenClBackend by_env{BackendOptions{}};
    EXPECT_NE(errorOf([&] { by_env.initialize(); }).find("matches 'no such device anywhere'"), std::string::npos);
    BackendOptions named;
    named.device = "cpu";  // the options win over the environment
    OpenClBackend by_option(named);
    EXPECT_NO_THROW(by_option.initialize());
  }
  {
    EnvVar search("FPPS_SEARCH", "brute");
    OpenClBackend brute{BackendOptions{}};
    brute.setTarget(target);
    brute.setSource(source);
    brute.moments(Eigen::Matrix4f::Identity(), 1.0);
    EXPECT_EQ(brute.lastSearch(), "brute");
    OpenClBackend grid(variant("", 0, 0, "grid"));  // the options win
    grid.setTarget(target);
    grid.setSource(source);
    grid.moments(Eigen::Matrix4f::Identity(), 1.0);
    EXPECT_EQ(grid.lastSearch(), "grid");
  }
  {
    EnvVar search("FPPS_SEARCH", "octree");
    EXPECT_THROW(OpenClBackend{BackendOptions{}}, std::invalid_argument);
  }
}

TEST(OpenClDevices, KernelSourcesFromAFolder) {
  const std::string empty = ::testing::TempDir() + "fpps_no_kernels_" + std::to_string(::getpid());
  std::filesystem::create_directories(empty);
  {
    EnvVar dir("FPPS_KERNEL_DIR", empty.c_str());
    OpenClBackend from_env{BackendOptions{}};
    const std::string e = errorOf([&] { from_env.initialize(); });
    EXPECT_NE(e.find(empty), std::string::npos) << "the error names the folder it read: " << e;
    BackendOptions named;
    named.kernel_dir = FPPS_SOURCE_KERNEL_DIR;  // the options win: the project's own sources build
    OpenClBackend from_option(named);
    EXPECT_NO_THROW(from_option.initialize());
  }
  // A folder whose kernel does not compile: the build log comes with the error.
  const std::string broken = empty + "_broken";
  std::filesystem::create_directories(broken);
  for (const auto& f : std::filesystem::directory_iterator(FPPS_SOURCE_KERNEL_DIR))
    std::filesystem::copy_file(f.path(), broken + "/" + f.path().filename().string(),
                               std::filesystem::copy_options::overwrite_existing);
  std::ofstream(broken + "/grid_accumulate.cl", std::ios::app) << "\nthis is not OpenCL C;\n";
  BackendOptions o;
  o.kernel_dir = broken;
  OpenClBackend b(o);
  const std::string e = errorOf([&] { b.initialize(); });
  EXPECT_NE(e.find("build log"), std::string::npos) << e;
  o.kernel_dir = "/tmp/a folder";  // build options cannot carry it: said, not a silent wrong path
  OpenClBackend spaced(o);
  EXPECT_NE(errorOf([&] { spaced.initialize(); }).find("has a space or quote"), std::string::npos);
}

}  // namespace
}  // namespace fpps
