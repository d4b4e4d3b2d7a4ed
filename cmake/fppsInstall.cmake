# Installs the library, its headers, the fpps tool, a CMake package
# (fppsConfig.cmake: fpps::fpps finds its own dependencies) and fpps.pc.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set_target_properties(fpps PROPERTIES VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR} EXPORT_NAME fpps)
# The installed tool finds a shared libfpps beside it, wherever the prefix.
set(installed fpps)
if(FPPS_BUILD_CLI)
  set_target_properties(fpps_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  list(APPEND installed fpps_cli)
endif()
install(TARGETS ${installed} EXPORT fppsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/fpps DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(FPPS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/fpps)
install(EXPORT fppsTargets NAMESPACE fpps:: DESTINATION ${FPPS_CMAKE_DIR})
set(FPPS_CONFIG_OPENMP ${OpenMP_CXX_FOUND})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/fppsConfig.cmake.in
  ${PROJECT_BINARY_DIR}/fppsConfig.cmake INSTALL_DESTINATION ${FPPS_CMAKE_DIR})
# 0.x releases break compatibility with every minor version (as the soname says).
write_basic_package_version_file(${PROJECT_BINARY_DIR}/fppsConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/fppsConfig.cmake ${PROJECT_BINARY_DIR}/fppsConfigVersion.cmake
  DESTINATION ${FPPS_CMAKE_DIR})

# pkg-config: a static libfpps needs its private dependencies on the link line.
set(pc_requires "eigen3")
set(pc_private_requires "liblz4")  # not flann.pc: it pulls in HDF5 and MPI; libflann_cpp and LZ4 suffice
set(pc_private_libs "-lflann_cpp")
if(OpenMP_CXX_FOUND)
  string(APPEND pc_private_libs " ${OpenMP_CXX_FLAGS}")
endif()
if(FPPS_WITH_OPENCL)
  string(APPEND pc_requires " OpenCL")
endif()
if(FPPS_WITH_XRT)
  string(APPEND pc_private_libs " ${FPPS_XRT_COREUTIL} ${FPPS_UUID}")
endif()
string(APPEND pc_private_libs " -pthread")
get_target_property(pc_defs fpps INTERFACE_COMPILE_DEFINITIONS)
set(pc_cflags "")
foreach(d IN LISTS pc_defs)
  string(APPEND pc_cflags " -D${d}")
endforeach()
if(BUILD_SHARED_LIBS)
  set(pc_libs "-L\${libdir} -lfpps")
  set(pc_libs_private "${pc_private_libs}")
  set(pc_requires_private "${pc_private_requires}")
else()
  set(pc_libs "-L\${libdir} -lfpps ${pc_private_libs}")
  set(pc_libs_private "")
  set(pc_requires "${pc_requires} ${pc_private_requires}")
  set(pc_requires_private "")
endif()
# Relocatable: the prefix is found from the .pc file's own place.
file(RELATIVE_PATH pc_up /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
configure_file(${PROJECT_SOURCE_DIR}/cmake/fpps.pc.in ${PROJECT_BINARY_DIR}/fpps.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/fpps.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
