config_interface -m_axi_auto_max_ports=true
# The target streams at one 32-bit coordinate per array and cycle: 128-bit AXI words (4 floats) keep
# its bursts ahead of it, where HLS's default widening to 512 bits makes each of a unit's seven
# masters a 512-bit path (and in SLR1 seven of them crossing to the HBM in SLR0).
config_interface -m_axi_max_widen_bitwidth 128
