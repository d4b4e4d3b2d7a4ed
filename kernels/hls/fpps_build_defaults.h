/* The default Alveo U50 build, written once: cmake/xclbin.cmake reads these
 * lines for FPPS_XCLBIN_PE, _CU, _CLOCK_MHZ and _MAX_TARGET, and `fpps
 * fpga-model` with no arguments describes this build. 64 PEs a compute unit,
 * one unit in each SLR, fit fpps's own DSP model (docs/alveo-u50.md). */
#ifndef FPPS_BUILD_DEFAULTS_H
#define FPPS_BUILD_DEFAULTS_H
#define FPPS_DEFAULT_PE 64
#define FPPS_DEFAULT_CU 2
#define FPPS_DEFAULT_CLOCK_MHZ 300
#define FPPS_DEFAULT_MAX_TARGET 131072
#endif
