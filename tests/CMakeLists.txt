find_package(GTest REQUIRED)
include(GoogleTest)

set(FPPS_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real test data (KITTI, bunny)")

function(fpps_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE fpps GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/kernels/cl)
  target_compile_definitions(${name} PRIVATE FPPS_DEFAULT_DATA_DIR="${FPPS_TEST_DATA_DIR}"
    FPPS_CLI_PATH="$<TARGET_FILE:fpps_cli>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

fpps_test(io_test io_test.cpp frame_stream_test.cpp)
fpps_test(estimation_test estimation_test.cpp convergence_test.cpp covariance_test.cpp gicp_test.cpp symmetric_test.cpp)
fpps_test(icp_test icp_test.cpp icp_settings_test.cpp)
fpps_test(grid_test grid_test.cpp k_nearest_test.cpp)
fpps_test(voxel_index_test voxel_index_test.cpp)
fpps_test(finite_cloud_test finite_cloud_test.cpp)
fpps_test(match_cache_test match_cache_test.cpp)
fpps_test(sequence_test sequence_test.cpp)
fpps_test(odometry_test odometry_test.cpp motion_prior_test.cpp)
fpps_test(localizer_test localizer_test.cpp map_tiles_test.cpp)
add_dependencies(localizer_test fpps_cli)
add_dependencies(sequence_test fpps_cli)
fpps_test(synthetic_sensors_test synthetic_sensors_test.cpp)
add_dependencies(synthetic_sensors_test fpps_cli)
fpps_test(bench_test bench_test.cpp)
add_dependencies(bench_test fpps_cli)
target_link_libraries(bench_test PRIVATE nlohmann_json::nlohmann_json)
if(PCL_FOUND)
  target_compile_definitions(bench_test PRIVATE FPPS_TEST_HAVE_PCL)
endif()
fpps_test(reliability_test reliability_test.cpp)
fpps_test(degeneracy_test degeneracy_test.cpp)
fpps_test(ties_test ties_test.cpp)
# The HLS wrapper natively, as CI can build it: plainly, and with the
# synthesis branch (the on-chip target copy) at a small capacity.
foreach(variant hls_wrapper_test hls_synthesis_test)
  fpps_test(${variant} hls_wrapper_test.cpp ${PROJECT_SOURCE_DIR}/kernels/hls/nn_accumulate_hls.cpp)
  target_include_directories(${variant} PRIVATE ${PROJECT_SOURCE_DIR}/kernels/cl ${PROJECT_SOURCE_DIR}/kernels/hls)
  target_compile_definitions(${variant} PRIVATE FPPS_HLS_SOURCE="${PROJECT_SOURCE_DIR}/kernels/hls/nn_accumulate_hls.cpp"
    FPPS_KERNEL_DIR="${PROJECT_SOURCE_DIR}/kernels/cl")
endforeach()
target_compile_definitions(hls_synthesis_test PRIVATE __SYNTHESIS__ FPPS_MAX_TARGET=64)
target_compile_options(hls_synthesis_test PRIVATE -Wno-unknown-pragmas)
fpps_test(point_to_plane_test point_to_plane_test.cpp)
fpps_test(cli_test cli_test.cpp)
add_dependencies(cli_test fpps_cli)
target_link_libraries(cli_test PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE FPPS_PROJECT_VERSION="${PROJECT_VERSION}")
fpps_test(plot_test plot_test.cpp)
add_dependencies(plot_test fpps_cli)
target_link_libraries(plot_test PRIVATE nlohmann_json::nlohmann_json)
add_test(NAME UpdateDocs.RegeneratesTablesAndChecksPages COMMAND bash ${PROJECT_SOURCE_DIR}/tests/update_docs_test.sh)
set_tests_properties(UpdateDocs.RegeneratesTablesAndChecksPages PROPERTIES ENVIRONMENT "FPPS=$<TARGET_FILE:fpps_cli>")
fpps_test(cli_flags_test cli_flags_test.cpp)
add_dependencies(cli_flags_test fpps_cli)
target_link_libraries(cli_flags_test PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(cli_flags_test PRIVATE FPPS_KERNEL_DIR="${PROJECT_SOURCE_DIR}/kernels/cl")

if(PCL_FOUND)
  fpps_test(pcl_parity_test pcl_parity_test.cpp)
  target_include_directories(pcl_parity_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(pcl_parity_test PRIVATE ${PCL_LIBRARIES})
  fpps_test(pcl_drop_in_test pcl_drop_in_test.cpp)
  target_include_directories(pcl_drop_in_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(pcl_drop_in_test PRIVATE ${PCL_LIBRARIES})
endif()

if(FPPS_WITH_OPENCL)
  fpps_test(opencl_test opencl_test.cpp)
  target_link_libraries(opencl_test PRIVATE OpenCL::OpenCL)
  target_include_directories(opencl_test PRIVATE ${PROJECT_SOURCE_DIR}/src/backend/opencl)
  target_compile_definitions(opencl_test PRIVATE FPPS_SOURCE_KERNEL_DIR="${PROJECT_SOURCE_DIR}/kernels/cl")
  add_dependencies(opencl_test fpps_cli)
endif()

if(FPPS_WITH_XRT)
  fpps_test(xrt_test xrt_test.cpp)
  target_include_directories(xrt_test SYSTEM PRIVATE ${FPPS_XRT_INCLUDE_DIR})
  # The xrt backend's host program through the HLS kernel run natively, as
  # plain C++ and with the synthesis branch (the on-chip target copy).
  foreach(variant xrt_hls_model_test xrt_hls_model_on_chip_test)
    fpps_test(${variant} xrt_hls_model_test.cpp ${PROJECT_SOURCE_DIR}/kernels/hls/nn_accumulate_hls.cpp)
    target_include_directories(${variant} PRIVATE ${PROJECT_SOURCE_DIR}/kernels/cl ${PROJECT_SOURCE_DIR}/kernels/hls)
  endforeach()
  target_compile_definitions(xrt_hls_model_on_chip_test PRIVATE __SYNTHESIS__)
  target_compile_options(xrt_hls_model_on_chip_test PRIVATE -Wno-unknown-pragmas)
endif()

# -DFPPS_BUILD_XCLBIN=ON on a machine without v++ must fail, saying what is missing.
add_test(NAME XclbinOptionWithoutVitisFailsClearly
  COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/xclbin_probe -DFPPS_BUILD_XCLBIN=ON
          -DFPPS_BUILD_TESTS=OFF -DFPPS_BUILD_BENCH=OFF -DFPPS_WITH_PCL=OFF -DFPPS_VPP=FPPS_VPP-NOTFOUND)
set_tests_properties(XclbinOptionWithoutVitisFailsClearly PROPERTIES PASS_REGULAR_EXPRESSION "needs Vitis's v\\+\\+")

# The xclbin build graph with a stand-in v++ that rejects what v++ would not
# take: both steps run, with the platform, PE width and clock, and the link
# config maps every argument of both compute units; the HLS C++ variant too.
set(probe ${CMAKE_CURRENT_BINARY_DIR}/xclbin_fake)
set(fake_vpp /tmp/fpps_fake_vpp_${PROJECT_VERSION}.sh)
set(xclbin_configure ${CMAKE_COMMAND} -S '${PROJECT_SOURCE_DIR}' -DFPPS_BUILD_XCLBIN=ON -DFPPS_VPP=${fake_vpp}
    -DFPPS_BUILD_TESTS=OFF -DFPPS_BUILD_BENCH=OFF -DFPPS_WITH_PCL=OFF -DFPPS_BUILD_PYTHON=OFF)
string(REPLACE ";" " " xclbin_configure "${xclbin_configure}")
add_test(NAME XclbinBuildGraphWithAStandInVpp
  COMMAND sh -c "rm -rf '${probe}' '${probe}_hls' /tmp/vpp.log && cp '${PROJECT_SOURCE_DIR}/tests/fake_vpp.sh' ${fake_vpp} && \
${xclbin_configure} -B '${probe}' -DFPPS_XCLBIN_PE=32 -DFPPS_XCLBIN_CU=2 >/dev/null && \
${CMAKE_COMMAND} --build '${probe}' --target xclbin >/dev/null && test -f '${probe}/fpps.xclbin' && \
grep -q 'sp=nn_accumulate_2.best_dist:HBM\\[14\\]' '${probe}/xclbin/link.cfg' && grep -q 'nk=nn_accumulate:2' '${probe}/xclbin/link.cfg' && \
grep -q 'slr=nn_accumulate_1:SLR0' '${probe}/xclbin/link.cfg' && grep -q 'slr=nn_accumulate_2:SLR1' '${probe}/xclbin/link.cfg' && \
grep -q 'FPPS_PE=32' /tmp/vpp.log && grep -q 'FPPS_MAX_TARGET=131072' /tmp/vpp.log && grep -q 'kernel_frequency 0:300' /tmp/vpp.log && \
grep -q -- '-c .*--hls.clock 300000000:nn_accumulate' /tmp/vpp.log && \
grep -q 'kernels/cl/nn_accumulate.cl' /tmp/vpp.log && \
${xclbin_configure} -B '${probe}_hls' -DFPPS_XCLBIN_HLS=ON >/dev/null && \
${CMAKE_COMMAND} --build '${probe}_hls' --target xclbin >/dev/null && test -f '${probe}_hls/fpps.xclbin' && \
grep -q 'kernels/hls/nn_accumulate_hls.cpp' /tmp/vpp.log && echo graph-ok")
set_tests_properties(XclbinBuildGraphWithAStandInVpp PROPERTIES PASS_REGULAR_EXPRESSION "graph-ok")
# The kernel's language follows v++'s release: OpenCL C before 2023.2, HLS C++
# from 2023.2 on (asking for OpenCL C there fails, saying why); the default
# build is kernels/hls/fpps_build_defaults.h's; a fifth unit would need HBM[32].
add_test(NAME XclbinKernelLanguageFollowsTheVitisRelease
  COMMAND sh -c "rm -rf '${probe}_v' /tmp/vpp.log && cp '${PROJECT_SOURCE_DIR}/tests/fake_vpp.sh' ${fake_vpp} && \
FPPS_FAKE_VPP_VERSION=2023.2 ${xclbin_configure} -B '${probe}_v' >/dev/null && \
${CMAKE_COMMAND} --build '${probe}_v' --target xclbin >/dev/null && grep -q 'kernels/hls/nn_accumulate_hls.cpp' /tmp/vpp.log && \
grep -q 'FPPS_PE=64' /tmp/vpp.log && grep -q 'nk=nn_accumulate:2' '${probe}_v/xclbin/link.cfg' && \
rm -rf '${probe}_v' && FPPS_FAKE_VPP_VERSION=2023.2 ${xclbin_configure} -B '${probe}_v' -DFPPS_XCLBIN_HLS=OFF 2>&1 | \
  grep -q 'no longer compiles OpenCL C' || exit 1; \
rm -rf '${probe}_v' && FPPS_FAKE_VPP_VERSION=2023.2 ${xclbin_configure} -B '${probe}_v' -DFPPS_XCLBIN_HLS=OFF >/dev/null 2>&1 && exit 1; \
rm -rf '${probe}_v' && ${xclbin_configure} -B '${probe}_v' -DFPPS_XCLBIN_CU=5 2>&1 | grep -q 'HBM\\[0:31\\]' || exit 1; \
rm -rf '${probe}_v' && FPPS_FAKE_VPP_VERSION=2022.2 ${xclbin_configure} -B '${probe}_v' 2>&1 | grep -q 'OpenCL C kernel' && \
echo language-ok")
set_tests_properties(XclbinKernelLanguageFollowsTheVitisRelease PROPERTIES PASS_REGULAR_EXPRESSION "language-ok")
# Both write the stand-in v++ and read its log at one path in /tmp: one at a
# time (ctest -j2 ran them together, and one removed the log the other read).
set_tests_properties(XclbinBuildGraphWithAStandInVpp XclbinKernelLanguageFollowsTheVitisRelease
                     PROPERTIES RESOURCE_LOCK fpps_fake_vpp)
# After the link, the kernel clock is read back from the xclbin (a stand-in
# xclbinutil printing a lowered clock): said when it is below the one asked.
add_test(NAME XclbinClockIsReadBackAfterTheLink
  COMMAND sh -c "u='${PROJECT_SOURCE_DIR}/tests/fake_xclbinutil.sh' s='${PROJECT_SOURCE_DIR}/cmake/xclbin_clock.cmake' && \
FPPS_FAKE_XCLBIN_MHZ=243 ${CMAKE_COMMAND} -DXCLBIN=x.xclbin -DASKED_MHZ=300 -DXCLBINUTIL=$u -P $s 2>&1 | \
  grep -q '243 MHz, not the 300 MHz asked' && \
FPPS_FAKE_XCLBIN_MHZ=300 ${CMAKE_COMMAND} -DXCLBIN=x.xclbin -DASKED_MHZ=300 -DXCLBINUTIL=$u -P $s 2>&1 | \
  grep -q '300 MHz, as asked' && \
${CMAKE_COMMAND} -DXCLBIN=x.xclbin -DASKED_MHZ=300 -DXCLBINUTIL= -P $s 2>&1 | grep -q 'no xclbinutil' && echo clock-ok")
set_tests_properties(XclbinClockIsReadBackAfterTheLink PROPERTIES PASS_REGULAR_EXPRESSION "clock-ok")
# AMD's XRT under $XILINX_XRT is found before Debian's (configuration only).
add_test(NAME XrtIsLookedForUnderXilinxXrtFirst
  COMMAND sh -c "x=${CMAKE_CURRENT_BINARY_DIR}/fake_xilinx_xrt && rm -rf $x ${probe}_x && mkdir -p $x/include/xrt $x/lib && \
touch $x/include/xrt/xrt_kernel.h && touch $x/lib/libxrt_coreutil.so && \
XILINX_XRT=$x ${CMAKE_COMMAND} -S '${PROJECT_SOURCE_DIR}' -B '${probe}_x' -DFPPS_BUILD_TESTS=OFF -DFPPS_BUILD_BENCH=OFF \
  -DFPPS_WITH_PCL=OFF -DFPPS_BUILD_PYTHON=OFF 2>&1 | grep 'xrt backend: ON' | grep -q \"$x/include $x/lib/libxrt_coreutil.so\" && \
echo xrt-order-ok")
set_tests_properties(XrtIsLookedForUnderXilinxXrtFirst PROPERTIES PASS_REGULAR_EXPRESSION "xrt-order-ok")
# The stand-in itself refuses unknown options, kernels, platforms and config keys.
add_test(NAME StandInVppRejectsWhatVppWouldNot
  COMMAND sh -c "export FPPS_FAKE_VPP_LOG=/dev/null; v='${PROJECT_SOURCE_DIR}/tests/fake_vpp.sh'; f='${PROJECT_SOURCE_DIR}/kernels/cl/nn_accumulate.cl'; \
c=/tmp/fpps_bad_$$.cfg; printf '[connectivity]\\nnk=nn_accumulate:1\\n' > $c; \
bash $v -c -t hw --platform xilinx_u50_gen3x16_xdma_5_202210_1 -k nn_accumulate --config $c -o /tmp/fpps_ok_$$.xo $f && \
! bash $v -c -t hw --platform xilinx_u50_gen3x16_xdma_5_202210_1 -k nn_accumulate --bogus -o /tmp/x.xo $f 2>/dev/null && \
! bash $v -c -t hw --platform xilinx_u280_gen3x16_xdma_1_202211_1 -k nn_accumulate -o /tmp/x.xo $f 2>/dev/null && \
! bash $v -c -t hw --platform xilinx_u50_gen3x16_xdma_5_202210_1 -k vadd -o /tmp/x.xo $f 2>/dev/null && \
printf '[connectivity]\\nnk=nn_accumulate:1\\nsp=nn_accumulate_1.r0:HBM[0]\\n' > $c && \
! bash $v -l -t hw --platform xilinx_u50_gen3x16_xdma_5_202210_1 --config $c -o /tmp/x.xclbin /tmp/fpps_ok_$$.xo 2>/dev/null && \
printf '[hls]\\nclock=300\\n' > $c && \
! bash $v -c -t hw --platform xilinx_u50_gen3x16_xdma_5_202210_1 -k nn_accumulate --config $c -o /tmp/x.xo $f 2>/dev/null && \
echo rejects-ok")
set_tests_properties(StandInVppRejectsWhatVppWouldNot PROPERTIES PASS_REGULAR_EXPRESSION "rejects-ok")

# The installed package: CMake and pkg-config consumers (examples/) build and
# run against a temporary prefix; the PCL drop-in example equals PCL.
add_test(NAME InstalledPackageConsumersBuildAndRun
  COMMAND ${CMAKE_COMMAND} -E env FPPS_REQUIRE_PCL=$<BOOL:${FPPS_REQUIRE_PCL}>
          bash ${PROJECT_SOURCE_DIR}/tools/test-install.sh ${PROJECT_BINARY_DIR} ${FPPS_TEST_DATA_DIR})
set_tests_properties(InstalledPackageConsumersBuildAndRun PROPERTIES PASS_REGULAR_EXPRESSION "install-ok" TIMEOUT 900)
