#!/bin/sh
# A stand-in for XRT's xclbinutil --info: the clock section of an xclbin
# built at FPPS_FAKE_XCLBIN_MHZ (the layout as xclbinutil prints it).
echo "Clocks"
echo "------"
echo "  Name:      DATA_CLK"
echo "  Index:     0"
echo "  Type:      DATA"
echo "  Frequency: ${FPPS_FAKE_XCLBIN_MHZ:-300} MHz"
