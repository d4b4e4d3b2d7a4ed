# fpps's examples, built as a user's own project would be: against an
# installed fpps (cmake -DCMAKE_PREFIX_PATH=<prefix>), not inside fpps's tree.
cmake_minimum_required(VERSION 3.16)
project(fpps_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(fpps 0.1 REQUIRED)

add_executable(align_files align_files.cpp)
target_link_libraries(align_files PRIVATE fpps::fpps)
add_executable(odometry_loop odometry_loop.cpp)
target_link_libraries(odometry_loop PRIVATE fpps::fpps)

# The PCL drop-in: one program, compiled as written for PCL and as switched.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK ON)  # PCL's registration and PCD reader need no VTK
find_package(PCL 1.13 QUIET COMPONENTS common io kdtree search registration)
if(PCL_FOUND)
  foreach(variant pcl fpps)
    add_executable(register_${variant} pcl_drop_in/register_scans.cpp)
    target_include_directories(register_${variant} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(register_${variant} PRIVATE ${PCL_LIBRARIES})
  endforeach()
  target_compile_definitions(register_fpps PRIVATE WITH_FPPS)
  target_link_libraries(register_fpps PRIVATE fpps::fpps)
endif()
message(STATUS "fpps examples: fpps ${fpps_VERSION}, PCL drop-in: ${PCL_FOUND}")
