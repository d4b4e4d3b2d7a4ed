# After v++ -l: the kernel clock fpps.xclbin was built at, read back with
# xclbinutil --info (v++ ends with status 0 when timing fails, having lowered
# the clock), against the one asked for. cmake -DXCLBIN=... -DASKED_MHZ=...
# [-DXCLBINUTIL=...] -P xclbin_clock.cmake. Its "Frequency: N MHz" lines are
# what xclbinutil prints for each clock; not checked against a real build here.
if(NOT XCLBINUTIL OR NOT EXISTS "${XCLBINUTIL}")
  message(WARNING "fpps: no xclbinutil to read fpps.xclbin's kernel clock: run 'xclbinutil --info --input ${XCLBIN}' "
                  "and check it is ${ASKED_MHZ} MHz, or read _x.*/reports/link/imp/impl_1_*_timing_summary_routed.rpt")
  return()
endif()
execute_process(COMMAND "${XCLBINUTIL}" --info --input "${XCLBIN}" OUTPUT_VARIABLE info ERROR_VARIABLE info
                RESULT_VARIABLE failed TIMEOUT 120)
string(REGEX MATCHALL "Frequency:[ \t]*[0-9]+[ \t]*MHz" clocks "${info}")
if(failed OR NOT clocks)
  message(WARNING "fpps: xclbinutil --info names no clock of ${XCLBIN}: check the kernel clock yourself")
  return()
endif()
set(lowest "")
foreach(clock ${clocks})
  string(REGEX REPLACE "[^0-9]" "" mhz "${clock}")
  if(lowest STREQUAL "" OR mhz LESS lowest)
    set(lowest ${mhz})
  endif()
endforeach()
if(lowest LESS ASKED_MHZ)
  message(WARNING "fpps: fpps.xclbin's kernel clock is ${lowest} MHz, not the ${ASKED_MHZ} MHz asked: timing failed "
                  "and v++ lowered it (see _x.*/reports/link/imp/impl_1_*_timing_summary_routed.rpt); "
                  "fpps fpga-model --clock ${lowest} estimates the latency at it")
else()
  message(STATUS "fpps: fpps.xclbin's kernel clock: ${lowest} MHz, as asked")
endif()
