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

#include "backend/xrt/xrt_backend.h"
#include "fpps/icp.h"
#include "fpps/synthetic.h"
#include "xclbin_writer.h"

namespace fpps {
namespace {

std::string xclbin() {
  const std::string path = ::testing::TempDir() + "fpps_noop_" + std::to_string(::getpid()) + ".xclbin";
  test::writeNoopXclbin(path);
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

BackendOptions withXclbin() {
  BackendOptions o;
  o.binary = xclbin();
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

TEST(Xrt, HardwareInitializeWithAPathSelectsTheXclbin) {
  useDebianXrt();
  setenv("XCL_EMULATION_MODE", "noop", 1);
  IterativeClosestPoint icp("xrt");
  EXPECT_NO_THROW(icp.hardwareInitialize(xclbin()));
  IterativeClosestPoint missing("xrt");
  EXPECT_THROW(missing.hardwareInitialize("/nonexistent.xclbin"), std::runtime_error);
}

}  // namespace
}  // namespace fpps
