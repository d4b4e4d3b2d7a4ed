# Fuzz targets for every reader, built with clang's libFuzzer and ASan/UBSan.
# tools/fuzz.sh configures, builds and runs them for a bounded time.
cmake_minimum_required(VERSION 3.16)
project(fpps_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/..)
add_library(fpps_readers STATIC
  ${root}/src/io/file_bytes.cpp ${root}/src/io/text_lines.cpp ${root}/src/io/kitti_bin.cpp ${root}/src/io/pcd.cpp
  ${root}/src/io/lzf.cpp ${root}/src/io/ply.cpp ${root}/src/io/cloud_io.cpp ${root}/src/io/sequence_io.cpp ${root}/src/io/frame_stream.cpp
  ${root}/src/cloud/point_cloud.cpp)
target_include_directories(fpps_readers PUBLIC ${root}/include ${root}/src ${root}/kernels/cl)
target_link_libraries(fpps_readers PUBLIC Eigen3::Eigen)
set(flags -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g -O1)
target_compile_options(fpps_readers PRIVATE ${flags})
set(n 0)
foreach(reader kitti_bin pcd ply poses calib matrix frame_stream)
  math(EXPR n "${n} + 1")
  add_executable(fuzz_${reader} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${reader} PRIVATE FPPS_FUZZ_READER=${n})
  target_compile_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${reader} PRIVATE fpps_readers)
endforeach()
