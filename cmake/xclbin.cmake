# -DFPPS_BUILD_XCLBIN=ON: build fpps.xclbin for an Alveo card with Vitis v++
# (2022.1/2022.2 for the OpenCL C kernel; FPPS_XCLBIN_HLS=ON compiles the HLS
# C++ wrapper instead, for Vitis 2023.2+). Without v++ configuration fails,
# saying so; without the option nothing changes.
option(FPPS_BUILD_XCLBIN "Build fpps.xclbin with Vitis v++" OFF)
if(NOT FPPS_BUILD_XCLBIN)
  return()
endif()
find_program(FPPS_VPP v++ HINTS $ENV{XILINX_VITIS}/bin)
if(NOT FPPS_VPP)
  message(FATAL_ERROR "FPPS_BUILD_XCLBIN needs Vitis's v++ on PATH (source /tools/Xilinx/Vitis/2022.2/settings64.sh); "
                      "see docs/alveo-u50.md")
endif()
set(FPPS_XCLBIN_TARGET hw CACHE STRING "v++ target: sw_emu, hw_emu or hw")
set_property(CACHE FPPS_XCLBIN_TARGET PROPERTY STRINGS sw_emu hw_emu hw)
set(FPPS_XCLBIN_PLATFORM xilinx_u50_gen3x16_xdma_5_202210_1 CACHE STRING "Vitis platform")
set(FPPS_XCLBIN_PE 16 CACHE STRING "PE array width: source points per pass over the target")
set(FPPS_XCLBIN_CU 1 CACHE STRING "compute units (nk=)")
set(FPPS_XCLBIN_CLOCK_MHZ 300 CACHE STRING "kernel clock (--kernel_frequency)")
option(FPPS_XCLBIN_HLS "Compile kernels/hls/nn_accumulate_hls.cpp (Vitis 2023.2+) instead of the OpenCL C kernel" OFF)

# sp=: the 7 pointer arguments of CU c on pseudo-channels 8c .. 8c+6; CUs alternate SLRs.
set(FPPS_XCLBIN_SP "")
set(FPPS_XCLBIN_SLR "")
math(EXPR last "${FPPS_XCLBIN_CU} - 1")
foreach(cu RANGE 0 ${last})
  math(EXPR base "8 * ${cu}")
  math(EXPR one "${cu} + 1")
  set(bank ${base})
  foreach(arg source tx ty tz partials best_index best_dist)
    string(APPEND FPPS_XCLBIN_SP "sp=nn_accumulate_${one}.${arg}:HBM[${bank}]\n")
    math(EXPR bank "${bank} + 1")
  endforeach()
  string(APPEND FPPS_XCLBIN_SLR "slr=nn_accumulate_${one}:SLR0\n")
endforeach()
set(out ${PROJECT_BINARY_DIR}/xclbin)
set(FPPS_XCLBIN_TCL ${PROJECT_SOURCE_DIR}/kernels/fpga/hls_config.tcl)
configure_file(${PROJECT_SOURCE_DIR}/kernels/fpga/link.cfg.in ${out}/link.cfg @ONLY)
configure_file(${PROJECT_SOURCE_DIR}/kernels/fpga/compile.cfg ${out}/compile.cfg @ONLY)
if(FPPS_XCLBIN_HLS)
  set(kernel_source ${PROJECT_SOURCE_DIR}/kernels/hls/nn_accumulate_hls.cpp)
else()
  set(kernel_source ${PROJECT_SOURCE_DIR}/kernels/cl/nn_accumulate.cl)
endif()
set(common -t ${FPPS_XCLBIN_TARGET} --platform ${FPPS_XCLBIN_PLATFORM} --temp_dir ${out}/_x.${FPPS_XCLBIN_TARGET})
add_custom_command(OUTPUT ${out}/nn_accumulate.xo
  COMMAND ${FPPS_VPP} -c ${common} -k nn_accumulate --config ${out}/compile.cfg -I ${PROJECT_SOURCE_DIR}/kernels/cl -I ${PROJECT_SOURCE_DIR}/kernels/hls
          -D FPPS_TASK=1 -D FPPS_FPGA=1 -D FPPS_PE=${FPPS_XCLBIN_PE} -o ${out}/nn_accumulate.xo ${kernel_source}
  DEPENDS ${kernel_source} ${PROJECT_SOURCE_DIR}/kernels/cl/fpps_common.h ${PROJECT_SOURCE_DIR}/kernels/cl/fpps_moments.h
          ${PROJECT_SOURCE_DIR}/kernels/cl/fpps_pe_array.h
  COMMENT "v++ -c: nn_accumulate (${FPPS_XCLBIN_TARGET}, ${FPPS_XCLBIN_PE} PEs)")
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/fpps.xclbin
  COMMAND ${FPPS_VPP} -l ${common} --config ${out}/link.cfg --kernel_frequency 0:${FPPS_XCLBIN_CLOCK_MHZ}
          -o ${PROJECT_BINARY_DIR}/fpps.xclbin ${out}/nn_accumulate.xo
  DEPENDS ${out}/nn_accumulate.xo ${out}/link.cfg
  COMMENT "v++ -l: fpps.xclbin for ${FPPS_XCLBIN_PLATFORM} at ${FPPS_XCLBIN_CLOCK_MHZ} MHz")
add_custom_target(xclbin ALL DEPENDS ${PROJECT_BINARY_DIR}/fpps.xclbin)
if(FPPS_XCLBIN_TARGET MATCHES "emu")
  find_program(FPPS_EMCONFIGUTIL emconfigutil HINTS $ENV{XILINX_VITIS}/bin)
  add_custom_command(TARGET xclbin POST_BUILD
    COMMAND ${FPPS_EMCONFIGUTIL} --platform ${FPPS_XCLBIN_PLATFORM} --od ${PROJECT_BINARY_DIR})
endif()
