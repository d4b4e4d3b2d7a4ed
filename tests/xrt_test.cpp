// The xrt backend without a card: its error paths, and the whole host path
// (device, load_xclbin, buffers, launch, wait, read-back) under XRT's noop
// shim with a project-made xclbin. The noop shim executes no kernel, so the
// computed values are not checked - only that nothing is lost on the way:
// the sums come back as the zeros the host cleared, which ICP reports as too
// few correspondences. Each test runs in its own process (ctest), as XRT
// keeps its shim for a process's lifetime.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>

#include "backend/on_chip_capacity.h"
#include "backend/xrt/xrt_backend.h"
#include "fpps/icp.h"
#include "fpps/synthetic.h"
#include "xclbin_writer.h"

namespace fpps {
namespace {

std::string xclbin(const test::XclbinShape& shape = {}) {
  const std::string path = ::testing::TempDir() + "fpps_noop_" + std::to_string(::getpid()) + "_" +
                           std::to_string(shape.compute_units) + (shape.value_arguments_as_buffers ? "_old" : "") +
                           ".xclbin";
  test::writeNoopXclbin(path, shape);
  return path;
}

// XRT looks for $XILINX_XRT/lib/libxrt_core.so.2 etc.; Debian installs them in
// the multiarch folder, so point XILINX_XRT at a folder of links to them.
void useDebianXrt() {
  const std::string root = ::testing::TempDir() + "fpps_xrt_root";
  std::system(("mkdir -p " + root + "/lib && for f in /usr/lib/x86_64-linux-gnu/libxrt_*.so.2; do ln -sf \"$f\" " +
               root + "/lib/; done")
                  .c_str());
  setenv("XILINX_XRT", root.c_str(), 1);
}

BackendOptions withXclbin(const test::XclbinShape& shape = {}) {
  BackendOptions o;
  o.binary = xclbin(shape);
  return o;
}

void expectError(Backend& b, const std::string& words) {
  try {
    b.initialize();
    FAIL() << "expected an error mentioning " << words;
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(Xrt, NeedsAnXclbin) {
  XrtBackend b({});
  expectError(b, ".xclbin");
}

TEST(Xrt, NamesAMissingXclbinBeforeTheEnvironment) {
  unsetenv("XILINX_XRT");
  BackendOptions o;
  o.binary = "/nonexistent/fpps.xclbin";
  XrtBackend b(o);
  expectError(b, "cannot read the xclbin '/nonexistent/fpps.xclbin': No such file or directory");
}

TEST(Xrt, SaysWhenXilinxXrtIsUnset) {
  unsetenv("XILINX_XRT");
  XrtBackend b(withXclbin());
  expectError(b, "XILINX_XRT is not set");
}

TEST(Xrt, SaysWhenThereIsNoCard) {
  useDebianXrt();
  unsetenv("XCL_EMULATION_MODE");
  XrtBackend b(withXclbin());
  expectError(b, "opening device 0 failed");
}

TEST(Xrt, RejectsABadDeviceIndex) {
  useDebianXrt();
  BackendOptions o = withXclbin();
  o.device = "first";
  XrtBackend b(o);
  expectError(b, "device must be an index");
}

TEST(Xrt, HostPathRunsEndToEndUnderTheNoopShim) {
  useDebianXrt();
  setenv("XCL_EMULATION_MODE", "noop", 1);
  IterativeClosestPoint icp("xrt", withXclbin());
  icp.hardwareInitialize();
  const PointCloud target = sampleStreetScene(3000, 1, 1), source = sampleStreetScene(300, 1, 2);
  icp.setInputTarget(target);
  icp.setInputSource(source);
  icp.setMaxCorrespondenceDistance(1.0);
  EXPECT_NO_THROW(icp.align());
  // Nothing computed the sums: they are the zeros the host wrote.
  EXPECT_EQ(icp.getStopReason(), StopReason::NotEnoughCorrespondences);
  EXPECT_NO_THROW(icp.getCorrespondences());
  EXPECT_NE(icp.backend().description().find("fpps_noop_"), std::string::npos);
}

// Two compute units, each with its own banks: each gets its own kernel
// handle and its share of the source, and the run goes through both.
TEST(Xrt, EveryComputeUnitIsOpenedAndGetsAShare) {
  useDebianXrt();
  setenv("XCL_EMULATION_MODE", "noop", 1);
  auto backend = std::make_unique<XrtBackend>(withXclbin({2, false}));
  XrtBackend* xrt = backend.get();
  IterativeClosestPoint icp(std::move(backend));
  icp.hardwareInitialize();
  EXPECT_EQ(xrt->computeUnits(), 2u);
  EXPECT_NE(xrt->description().find("2 compute units"), std::string::npos) << xrt->description();
  icp.setInputTarget(sampleStreetScene(3000, 1, 1));
  icp.setInputSource(sampleStreetScene(301, 1, 2));
  EXPECT_NO_THROW(icp.align());
  EXPECT_EQ(icp.getStopReason(), StopReason::NotEnoughCorrespondences);  // noop computed nothing
  const auto shares = xrt_detail::splitAcross(301, 2);
  EXPECT_EQ(shares, (std::vector<std::pair<std::size_t, std::size_t>>{{0, 151}, {151, 150}}));
  EXPECT_EQ(xrt_detail::splitAcross(1, 3)[2].second, 0u);
}

// An xclbin whose kernel takes the transform as buffers (an HLS wrapper with
// float[4] parameters) would read this host's values as addresses: refused.
TEST(Xrt, RefusesAnXclbinWhoseArgumentsDifferFromTheHosts) {
  useDebianXrt();
  setenv("XCL_EMULATION_MODE", "noop", 1);
  XrtBackend b(withXclbin({1, true}));
  expectError(b, "argument 6 (r0) is a buffer, this host passes a 16-byte value");
}

TEST(Xrt, ARefusedTargetNamesTheCapacity) {
  FixedPointSums refused{};
  refused[0] = -131072;
  try {
    checkOnChipCapacity(refused[0], 200000);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("200000 points exceed the kernel's on-chip capacity of 131072"),
              std::string::npos)
        << e.what();
  }
  FixedPointSums fine{};
  fine[0] = 5;
  EXPECT_NO_THROW(checkOnChipCapacity(fine[0], 10));
}

TEST(Xrt, RunTimeoutGrowsWithTheWorkAndUnderEmulation) {
  unsetenv("FPPS_XRT_TIMEOUT_S");
  unsetenv("XCL_EMULATION_MODE");
  const auto small = xrt_detail::runTimeout(1e6), big = xrt_detail::runTimeout(1e12);
  EXPECT_GE(small.count(), 10000);
  EXPECT_GT(big.count(), 100 * small.count());
  setenv("XCL_EMULATION_MODE", "hw_emu", 1);
  EXPECT_GT(xrt_detail::runTimeout(4096.0 * 122000).count(), 600000) << "hw_emu at real sizes takes minutes";
  setenv("FPPS_XRT_TIMEOUT_S", "2.5", 1);
  EXPECT_EQ(xrt_detail::runTimeout(1e12).count(), 2500);
  unsetenv("FPPS_XRT_TIMEOUT_S");
  unsetenv("XCL_EMULATION_MODE");
}

TEST(Xrt, HardwareInitializeWithAPathSelectsTheXclbin) {
  useDebianXrt();
  setenv("XCL_EMULATION_MODE", "noop", 1);
  IterativeClosestPoint icp("xrt");
  EXPECT_NO_THROW(icp.hardwareInitialize(xclbin()));
  IterativeClosestPoint missing("xrt");
  EXPECT_THROW(missing.hardwareInitialize("/nonexistent.xclbin"), std::runtime_error);
}

// The device (and every other option) the ICP was made with outlives the
// new binary: a bad index is still refused.
TEST(Xrt, HardwareInitializeWithAPathKeepsTheOtherOptions) {
  useDebianXrt();
  setenv("XCL_EMULATION_MODE", "noop", 1);
  BackendOptions o;
  o.device = "first";
  o.threads = 1;
  o.kernel_dir = "/kernels";
  IterativeClosestPoint icp("xrt", o);
  try {
    icp.hardwareInitialize(xclbin());
    ADD_FAILURE() << "the device given to the ICP was dropped";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("device must be an index"), std::string::npos) << e.what();
  }
  EXPECT_EQ(icp.getBackendOptions().device, "first");
  EXPECT_EQ(icp.getBackendOptions().threads, 1);
  EXPECT_EQ(icp.getBackendOptions().kernel_dir, "/kernels");
  EXPECT_EQ(icp.getBackendOptions().binary, xclbin());
}

}  // namespace
}  // namespace fpps
