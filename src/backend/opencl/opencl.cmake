# Included from src/CMakeLists.txt so the generated source belongs to that directory.
find_package(OpenCL REQUIRED)

file(GLOB FPPS_KERNEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/cl/*.cl ${PROJECT_SOURCE_DIR}/kernels/cl/*.h)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp)
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded} -DKERNEL_DIR=${PROJECT_SOURCE_DIR}/kernels/cl
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${FPPS_KERNEL_SOURCES} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels")

set(dir ${CMAKE_CURRENT_SOURCE_DIR}/backend/opencl)
target_sources(fpps PRIVATE ${dir}/cl_runtime.cpp ${dir}/opencl_backend.cpp ${dir}/opencl_devices.cpp ${embedded})
target_include_directories(fpps PRIVATE ${dir})
target_link_libraries(fpps PUBLIC OpenCL::OpenCL)
target_compile_definitions(fpps PUBLIC FPPS_HAVE_OPENCL)
