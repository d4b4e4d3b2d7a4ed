find_package(GTest REQUIRED)
include(GoogleTest)

set(FPPS_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real test data (KITTI, bunny)")

function(fpps_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE fpps GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE FPPS_DEFAULT_DATA_DIR="${FPPS_TEST_DATA_DIR}"
    FPPS_CLI_PATH="$<TARGET_FILE:fpps_cli>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

fpps_test(io_test io_test.cpp)
fpps_test(estimation_test estimation_test.cpp convergence_test.cpp)
fpps_test(icp_test icp_test.cpp)
fpps_test(grid_test grid_test.cpp)
fpps_test(cli_test cli_test.cpp)
add_dependencies(cli_test fpps_cli)
target_link_libraries(cli_test PRIVATE nlohmann_json::nlohmann_json)

if(PCL_FOUND)
  fpps_test(pcl_parity_test pcl_parity_test.cpp)
  target_include_directories(pcl_parity_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(pcl_parity_test PRIVATE ${PCL_LIBRARIES})
endif()

if(FPPS_WITH_OPENCL)
  fpps_test(opencl_test opencl_test.cpp)
  target_link_libraries(opencl_test PRIVATE OpenCL::OpenCL)
  target_include_directories(opencl_test PRIVATE ${PROJECT_SOURCE_DIR}/src/backend/opencl)
  add_dependencies(opencl_test fpps_cli)
endif()
