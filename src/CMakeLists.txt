# The library, laid out as the pipeline: io -> cloud -> backend -> estimation
# -> convergence -> registration (the ICP loop), and on it the rooms that use
# it: the local map, odometry (deskew, motion prior) and localization. Each
# folder includes only the ones before it.
add_library(fpps
  io/file_bytes.cpp io/text_lines.cpp io/kitti_bin.cpp io/pcd.cpp io/lzf.cpp io/ply.cpp io/cloud_io.cpp io/sequence_io.cpp io/frame_stream.cpp
  cloud/point_cloud.cpp cloud/point_box.cpp cloud/distinct_points.cpp cloud/finite_cloud.cpp cloud/sampling.cpp cloud/radix_sort.cpp cloud/spatial_order.cpp cloud/synthetic.cpp cloud/synthetic_lidar.cpp cloud/normals.cpp cloud/scan_range.cpp cloud/target_grid.cpp cloud/k_nearest.cpp
  backend/moments.cpp backend/fixed_point_moments.cpp backend/registry.cpp backend/flann_backend.cpp backend/cpu_grid_backend.cpp
  estimation/umeyama.cpp estimation/point_to_plane.cpp estimation/covariance.cpp estimation/gicp.cpp estimation/target_normals.cpp estimation/cost_registry.cpp estimation/method.cpp estimation/point_to_point_cost.cpp estimation/point_to_plane_cost.cpp estimation/gicp_cost.cpp estimation/symmetric_cost.cpp
  convergence/convergence.cpp
  registration/icp.cpp registration/icp_settings.cpp registration/anderson.cpp
  map/local_map.cpp map/map_tiles.cpp map/tile_cache.cpp
  odometry/odometry.cpp odometry/deskew.cpp odometry/adaptive_threshold.cpp odometry/motion_prior.cpp
  localization/localizer.cpp
  evaluation/trajectory_metrics.cpp evaluation/svg_plot.cpp version.cpp)
add_library(fpps::fpps ALIAS fpps)
target_include_directories(fpps PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(fpps PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/kernels/cl)
target_link_libraries(fpps PUBLIC Eigen3::Eigen PRIVATE flann::flann_cpp Threads::Threads)
if(OpenMP_CXX_FOUND)
  target_link_libraries(fpps PRIVATE OpenMP::OpenMP_CXX)  # FLANN's multi-threaded queries
endif()
set_target_properties(fpps PROPERTIES POSITION_INDEPENDENT_CODE ON)
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS "FPPS_VERSION=\"${PROJECT_VERSION}\"")
if(FPPS_WHEEL)  # the xrt backend's absence says why
  set_source_files_properties(backend/registry.cpp PROPERTIES COMPILE_DEFINITIONS FPPS_WHEEL)
endif()

if(FPPS_WITH_OPENCL)
  include(backend/opencl/opencl.cmake)
endif()
if(FPPS_WITH_XRT)
  target_sources(fpps PRIVATE backend/xrt/xrt_backend.cpp backend/xrt/xrt_card.cpp)
  # XRT's include folder has its own CL/ headers: keep it away from the OpenCL sources.
  set_source_files_properties(backend/xrt/xrt_card.cpp PROPERTIES COMPILE_OPTIONS "-isystem;${FPPS_XRT_INCLUDE_DIR}")
  target_link_libraries(fpps PRIVATE ${FPPS_XRT_COREUTIL} ${FPPS_UUID} Threads::Threads)
  target_compile_definitions(fpps PUBLIC FPPS_HAVE_XRT)
endif()

if(FPPS_BUILD_CLI)  # the fpps tool (in the Python wheel too, behind its fpps command)
  add_executable(fpps_cli cli/main.cpp cli/icp_flags.cpp cli/align_command.cpp cli/devices_command.cpp
    cli/synth_command.cpp cli/odometry_command.cpp cli/eval_command.cpp
    cli/bench_command.cpp cli/bench_decisions.cpp cli/bench_plot.cpp cli/bench_pairs.cpp cli/bench_profile.cpp cli/bench_sweep.cpp cli/pcl_baseline.cpp cli/fpga_model_command.cpp cli/map_command.cpp cli/localize_command.cpp cli/cli_support.cpp)
  set_target_properties(fpps_cli PROPERTIES OUTPUT_NAME fpps RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_link_libraries(fpps_cli PRIVATE fpps CLI11::CLI11 nlohmann_json::nlohmann_json)
  # The library's SVG plot pieces; the default Alveo build (fpga-model).
  target_include_directories(fpps_cli PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/kernels/hls)
  if(PCL_FOUND)  # PCL's own ICP as the bench baseline
    target_compile_definitions(fpps_cli PRIVATE FPPS_WITH_PCL_BASELINE)
    target_include_directories(fpps_cli SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(fpps_cli PRIVATE ${PCL_LIBRARIES})
  endif()
  if(SKBUILD)  # the wheel: the package's fpps command runs it
    install(TARGETS fpps_cli RUNTIME DESTINATION fpps/bin)
  endif()
endif()

if(FPPS_INSTALL)
  include(${PROJECT_SOURCE_DIR}/cmake/fppsInstall.cmake)
endif()
