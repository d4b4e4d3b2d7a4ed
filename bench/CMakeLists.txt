find_package(OpenMP REQUIRED COMPONENTS CXX)
# The native yardstick is built for this machine's vector units.
add_library(fpps_native_bruteforce STATIC native_bruteforce.cpp)
target_compile_options(fpps_native_bruteforce PRIVATE -O3 -march=native)
target_link_libraries(fpps_native_bruteforce PUBLIC OpenMP::OpenMP_CXX)
target_include_directories(fpps_native_bruteforce PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(fpps_kernel_bench kernel_bench.cpp)
target_link_libraries(fpps_kernel_bench PRIVATE fpps fpps_native_bruteforce)
target_include_directories(fpps_kernel_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/kernels/cl ${PROJECT_SOURCE_DIR}/src/backend/opencl)
set_target_properties(fpps_kernel_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

find_package(benchmark CONFIG)
if(benchmark_FOUND)
  add_executable(fpps_micro_bench micro_bench.cpp)
  target_link_libraries(fpps_micro_bench PRIVATE fpps fpps_native_bruteforce benchmark::benchmark)
  target_include_directories(fpps_micro_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/src/backend/opencl
                                                      ${PROJECT_SOURCE_DIR}/kernels/cl)
  set_target_properties(fpps_micro_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()

add_executable(fpps_align_call align_call.cpp)
target_link_libraries(fpps_align_call PRIVATE fpps)
set_target_properties(fpps_align_call PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(fpps_knn_bench knn_bench.cpp)
target_link_libraries(fpps_knn_bench PRIVATE fpps OpenMP::OpenMP_CXX)
target_include_directories(fpps_knn_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/kernels/cl)
set_target_properties(fpps_knn_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
