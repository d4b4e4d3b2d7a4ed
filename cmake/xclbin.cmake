# -DFPPS_BUILD_XCLBIN=ON: build fpps.xclbin for an Alveo card with Vitis v++.
# The kernel's language follows v++'s release (v++ --version): the OpenCL C
# kernel (kernels/cl/nn_accumulate.cl) before 2023.2, the HLS C++ wrapper
# (kernels/hls) from 2023.2 on, whose v++ no longer compiles OpenCL C;
# FPPS_XCLBIN_HLS=ON/OFF overrides where the release allows it. Without v++
# configuration fails, saying so; without the option nothing changes.
option(FPPS_BUILD_XCLBIN "Build fpps.xclbin with Vitis v++" OFF)
if(NOT FPPS_BUILD_XCLBIN)
  return()
endif()
find_program(FPPS_VPP v++ HINTS $ENV{XILINX_VITIS}/bin)
if(NOT FPPS_VPP)
  message(FATAL_ERROR "FPPS_BUILD_XCLBIN needs Vitis's v++ on PATH (source /tools/Xilinx/Vitis/2023.2/settings64.sh); "
                      "see docs/alveo-u50.md")
endif()
execute_process(COMMAND ${FPPS_VPP} --version OUTPUT_VARIABLE vpp_banner ERROR_VARIABLE vpp_banner TIMEOUT 120)
if(NOT vpp_banner MATCHES "v\\+\\+ v?([0-9][0-9][0-9][0-9])\\.([0-9])")
  message(FATAL_ERROR "fpps: cannot read the Vitis release from '${FPPS_VPP} --version' (${vpp_banner}); "
                      "set -DFPPS_XCLBIN_HLS=ON (Vitis 2023.2 and later) or OFF (earlier) yourself")
endif()
set(FPPS_VPP_RELEASE "${CMAKE_MATCH_1}.${CMAKE_MATCH_2}")
if(FPPS_VPP_RELEASE VERSION_GREATER_EQUAL 2023.2)
  if(DEFINED FPPS_XCLBIN_HLS AND NOT FPPS_XCLBIN_HLS)
    message(FATAL_ERROR "fpps: v++ ${FPPS_VPP_RELEASE} no longer compiles OpenCL C kernels: "
                        "drop -DFPPS_XCLBIN_HLS=OFF (the HLS C++ kernel is the default from 2023.2 on)")
  endif()
  set(hls_default ON)
else()
  set(hls_default OFF)
endif()
option(FPPS_XCLBIN_HLS "Compile kernels/hls/nn_accumulate_hls.cpp instead of the OpenCL C kernel" ${hls_default})
if(FPPS_XCLBIN_HLS)
  message(STATUS "fpps: v++ ${FPPS_VPP_RELEASE}: compiling the HLS C++ kernel (kernels/hls)")
else()
  message(STATUS "fpps: v++ ${FPPS_VPP_RELEASE}: compiling the OpenCL C kernel (kernels/cl)")
endif()
set(FPPS_XCLBIN_TARGET hw CACHE STRING "v++ target: sw_emu, hw_emu or hw")
set_property(CACHE FPPS_XCLBIN_TARGET PROPERTY STRINGS sw_emu hw_emu hw)
if(FPPS_XCLBIN_TARGET STREQUAL "sw_emu" AND FPPS_VPP_RELEASE VERSION_GREATER_EQUAL 2025.1)
  message(FATAL_ERROR "fpps: v++ ${FPPS_VPP_RELEASE} has no software emulation (removed in 2025.1): use hw_emu or hw")
elseif(FPPS_XCLBIN_TARGET STREQUAL "sw_emu" AND FPPS_VPP_RELEASE VERSION_GREATER_EQUAL 2024.2)
  message(WARNING "fpps: software emulation is deprecated from Vitis 2024.2 (removed in 2025.1)")
endif()
set(FPPS_XCLBIN_PLATFORM xilinx_u50_gen3x16_xdma_5_202210_1 CACHE STRING "Vitis platform")
# The defaults, written once in kernels/hls/fpps_build_defaults.h (fpps fpga-model reads them too).
file(STRINGS ${PROJECT_SOURCE_DIR}/kernels/hls/fpps_build_defaults.h defaults REGEX "^#define FPPS_DEFAULT_")
foreach(line ${defaults})
  string(REGEX MATCH "^#define FPPS_DEFAULT_([A-Z_]+) ([0-9]+)" _ "${line}")
  set(default_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
endforeach()
set(FPPS_XCLBIN_PE ${default_PE} CACHE STRING "PE array width: source points per pass over the target")
set(FPPS_XCLBIN_CU ${default_CU} CACHE STRING "compute units (nk=), one per SLR in turn, at most 4")
set(FPPS_XCLBIN_CLOCK_MHZ ${default_CLOCK_MHZ} CACHE STRING "kernel clock (--kernel_frequency)")
set(FPPS_XCLBIN_MAX_TARGET ${default_MAX_TARGET} CACHE STRING
    "HLS kernel: target points copied on chip (FPPS_MAX_TARGET, a multiple of 16); larger targets are refused")
# Each unit's 7 pointer arguments take pseudo-channels 8c .. 8c+6 of HBM[0:31]: a fifth unit would need HBM[32].
if(NOT FPPS_XCLBIN_CU MATCHES "^[1-4]$")
  message(FATAL_ERROR "FPPS_XCLBIN_CU=${FPPS_XCLBIN_CU}: the U50 has HBM[0:31] and each compute unit takes 8 "
                      "pseudo-channels, so 1 to 4 units")
endif()
math(EXPR max_target_rest "${FPPS_XCLBIN_MAX_TARGET} % 16")
if(NOT FPPS_XCLBIN_MAX_TARGET MATCHES "^[0-9]+$" OR NOT max_target_rest EQUAL 0 OR FPPS_XCLBIN_MAX_TARGET LESS 16)
  message(FATAL_ERROR "FPPS_XCLBIN_MAX_TARGET=${FPPS_XCLBIN_MAX_TARGET}: a positive multiple of 16")
endif()

# sp=: the 7 pointer arguments of CU c on pseudo-channels 8c .. 8c+6; slr=: units alternate SLR0 and SLR1.
set(FPPS_XCLBIN_SP "")
set(FPPS_XCLBIN_SLR "")
math(EXPR last "${FPPS_XCLBIN_CU} - 1")
foreach(cu RANGE 0 ${last})
  math(EXPR base "8 * ${cu}")
  math(EXPR one "${cu} + 1")
  math(EXPR slr "${cu} % 2")
  set(bank ${base})
  foreach(arg source tx ty tz partials best_index best_dist)
    string(APPEND FPPS_XCLBIN_SP "sp=nn_accumulate_${one}.${arg}:HBM[${bank}]\n")
    math(EXPR bank "${bank} + 1")
  endforeach()
  string(APPEND FPPS_XCLBIN_SLR "slr=nn_accumulate_${one}:SLR${slr}\n")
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
          --hls.clock ${FPPS_XCLBIN_CLOCK_MHZ}000000:nn_accumulate
          -D FPPS_TASK=1 -D FPPS_FPGA=1 -D FPPS_PE=${FPPS_XCLBIN_PE} -D FPPS_MAX_TARGET=${FPPS_XCLBIN_MAX_TARGET} -o ${out}/nn_accumulate.xo ${kernel_source}
  DEPENDS ${kernel_source} ${PROJECT_SOURCE_DIR}/kernels/cl/fpps_common.h ${PROJECT_SOURCE_DIR}/kernels/cl/fpps_moments.h
          ${PROJECT_SOURCE_DIR}/kernels/cl/fpps_pe_array.h ${PROJECT_SOURCE_DIR}/kernels/hls/fpps_build_defaults.h
  COMMENT "v++ -c: nn_accumulate (${FPPS_XCLBIN_TARGET}, ${FPPS_XCLBIN_PE} PEs, scheduled for ${FPPS_XCLBIN_CLOCK_MHZ} MHz)")
find_program(FPPS_XCLBINUTIL xclbinutil HINTS $ENV{XILINX_XRT}/bin /opt/xilinx/xrt/bin)
if(NOT FPPS_XCLBINUTIL)
  set(FPPS_XCLBINUTIL "")
endif()
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/fpps.xclbin
  COMMAND ${FPPS_VPP} -l ${common} --config ${out}/link.cfg --kernel_frequency 0:${FPPS_XCLBIN_CLOCK_MHZ}
          -o ${PROJECT_BINARY_DIR}/fpps.xclbin ${out}/nn_accumulate.xo
  COMMAND ${CMAKE_COMMAND} -DXCLBIN=${PROJECT_BINARY_DIR}/fpps.xclbin -DASKED_MHZ=${FPPS_XCLBIN_CLOCK_MHZ}
          -DXCLBINUTIL=${FPPS_XCLBINUTIL} -P ${PROJECT_SOURCE_DIR}/cmake/xclbin_clock.cmake
  DEPENDS ${out}/nn_accumulate.xo ${out}/link.cfg
  COMMENT "v++ -l: fpps.xclbin for ${FPPS_XCLBIN_PLATFORM} at ${FPPS_XCLBIN_CLOCK_MHZ} MHz")
add_custom_target(xclbin ALL DEPENDS ${PROJECT_BINARY_DIR}/fpps.xclbin)
if(FPPS_XCLBIN_TARGET MATCHES "emu")
  find_program(FPPS_EMCONFIGUTIL emconfigutil HINTS $ENV{XILINX_VITIS}/bin)
  add_custom_command(TARGET xclbin POST_BUILD
    COMMAND ${FPPS_EMCONFIGUTIL} --platform ${FPPS_XCLBIN_PLATFORM} --od ${PROJECT_BINARY_DIR})
endif()
