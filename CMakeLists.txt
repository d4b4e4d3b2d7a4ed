cmake_minimum_required(VERSION 3.16)
project(fpps VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FPPS_WITH_OPENCL "Build the OpenCL backend" ON)
option(FPPS_WITH_PCL "Use PCL when found (parity tests, PCL baseline in benchmarks)" ON)
option(FPPS_REQUIRE_PCL "Fail configuration when PCL is missing (CI)" OFF)
option(FPPS_BUILD_TESTS "Build the tests" ON)
option(FPPS_REQUIRE_OPENCL "Fail configuration when OpenCL is missing (CI)" OFF)
option(FPPS_NATIVE "Optimise for this machine's CPU (-march=native)" OFF)
option(FPPS_NO_CLONES "Only the baseline code: no AVX2 clones chosen at load time (the same results, bit for bit)" OFF)
option(FPPS_BUILD_PYTHON "Build the Python module (pip install . turns it on)" OFF)
option(FPPS_BUILD_CLI "Build the fpps command-line tool" ON)
option(FPPS_INSTALL "Install the library, headers, tool and CMake/pkg-config packages" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(flann CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP COMPONENTS CXX)

# Host float arithmetic must not be contracted into FMAs: the kernels run with
# FP_CONTRACT OFF and both sides must compute bit-identical distances.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-trapping-math)
if(FPPS_NATIVE)
  add_compile_options(-march=native)
endif()
if(FPPS_NO_CLONES)
  add_compile_definitions(FPPS_NO_CLONES)
endif()

if(FPPS_WITH_PCL)
  set(CMAKE_DISABLE_FIND_PACKAGE_VTK ON)  # PCL's registration needs no VTK; VTK's config breaks generation
  find_package(PCL 1.13 QUIET COMPONENTS common kdtree search registration features)
endif()
if(FPPS_REQUIRE_PCL AND NOT PCL_FOUND)
  message(FATAL_ERROR "FPPS_REQUIRE_PCL is ON but PCL 1.13 was not found (apt-get install libpcl-dev)")
endif()
message(STATUS "fpps: PCL parity and baseline: ${PCL_FOUND}")

if(FPPS_WITH_OPENCL)
  find_package(OpenCL)
  if(NOT OpenCL_FOUND)
    message(WARNING "fpps: OpenCL not found; building without the opencl backend")
    set(FPPS_WITH_OPENCL OFF)
  endif()
endif()
if(FPPS_REQUIRE_OPENCL AND NOT FPPS_WITH_OPENCL)
  message(FATAL_ERROR "FPPS_REQUIRE_OPENCL is ON but the OpenCL backend is not built (apt-get install ocl-icd-opencl-dev opencl-clhpp-headers)")
endif()

# XRT (Debian's libxrt-dev or AMD's /opt/xilinx/xrt): the "xrt" backend.
# pkg-config's xrt.pc is broken on Debian, so the pieces are found directly.
option(FPPS_WITH_XRT "Build the xrt backend when XRT is found" ON)
# The portable wheel (tools/build-wheel.sh) leaves XRT out: an Alveo host's XRT must match its card's
# driver, so it is never bundled; the backend's error then says how to get it.
option(FPPS_WHEEL "Build for the portable wheel (no XRT, said so)" OFF)
if(FPPS_WHEEL)
  set(FPPS_WITH_XRT OFF)
endif()
option(FPPS_REQUIRE_XRT "Fail configuration when XRT's user space is missing (CI)" OFF)
if(FPPS_WITH_XRT)
  # AMD's XRT ($XILINX_XRT, as its setup.sh sets it, else /opt/xilinx/xrt) before Debian's: the card needs the
  # XRT of its Vitis release. HINTS are searched before the system's folders, PATHS after them.
  find_path(FPPS_XRT_INCLUDE_DIR xrt/xrt_kernel.h HINTS $ENV{XILINX_XRT}/include /opt/xilinx/xrt/include
            PATHS /usr/include/xrt)
  find_library(FPPS_XRT_COREUTIL xrt_coreutil HINTS $ENV{XILINX_XRT}/lib /opt/xilinx/xrt/lib)
  find_library(FPPS_UUID uuid)
  if(NOT FPPS_XRT_INCLUDE_DIR OR NOT FPPS_XRT_COREUTIL OR NOT FPPS_UUID)
    message(STATUS "fpps: XRT not found: no xrt backend (on an Alveo host: AMD's XRT .deb for the card's Vitis "
                   "release, then source /opt/xilinx/xrt/setup.sh; Debian's libxrt-dev uuid-dev are a second, "
                   "user-space XRT, for building and the noop-shim tests only)")
    set(FPPS_WITH_XRT OFF)
  endif()
endif()
if(FPPS_REQUIRE_XRT AND NOT FPPS_WITH_XRT)
  message(FATAL_ERROR "FPPS_REQUIRE_XRT is ON but the xrt backend is not built (an Alveo host: source "
                      "/opt/xilinx/xrt/setup.sh after AMD's XRT .deb; elsewhere: apt-get install libxrt-dev uuid-dev)")
endif()
message(STATUS "fpps: xrt backend: ${FPPS_WITH_XRT} ${FPPS_XRT_INCLUDE_DIR} ${FPPS_XRT_COREUTIL}")

include(cmake/xclbin.cmake)

add_subdirectory(src)
if(FPPS_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(FPPS_BUILD_TESTS)
  if(NOT FPPS_BUILD_CLI)
    message(FATAL_ERROR "FPPS_BUILD_TESTS needs FPPS_BUILD_CLI (tests run the tool)")
  endif()
  enable_testing()
  add_subdirectory(tests)
endif()

option(FPPS_BUILD_BENCH "Build the benchmarks" ON)
if(FPPS_BUILD_BENCH AND FPPS_WITH_OPENCL)
  add_subdirectory(bench)
endif()
