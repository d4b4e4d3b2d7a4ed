#!/usr/bin/env bash
# A build without OpenCL (and without PCL), as a user without them gets it:
# it must configure, build and pass its tests (the flann and cpu backends).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-no-opencl
cmake -S . -B "$build" -DFPPS_WITH_OPENCL=OFF -DFPPS_WITH_PCL=OFF -DFPPS_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j2
ctest --test-dir "$build" --output-on-failure -j2
