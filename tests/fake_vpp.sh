#!/usr/bin/env bash
# Stands in for Vitis's v++ in a test of the xclbin build graph: records its
# arguments and creates the file named by -o.
echo "v++ $*" >> "$(dirname "$0")/vpp.log" 2>/dev/null || true
while [ $# -gt 0 ]; do
  if [ "$1" = "-o" ]; then mkdir -p "$(dirname "$2")" && echo fake > "$2"; fi
  shift
done
