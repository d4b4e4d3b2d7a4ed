#!/usr/bin/env bash
# A build without OpenCL (and without PCL), as a user without them gets it:
# it must configure, build and pass its tests (the flann and cpu backends).
# It is also built without the AVX2 clones (FPPS_NO_CLONES: the baseline code
# only, as on a CPU without AVX2), and its transforms and trajectories must
# equal the main build's (build/, with the clones this CPU picks) bit for bit.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-no-opencl
cmake -S . -B "$build" -DFPPS_WITH_OPENCL=OFF -DFPPS_WITH_PCL=OFF -DFPPS_BUILD_BENCH=OFF -DFPPS_NO_CLONES=ON >/dev/null
cmake --build "$build" -j2
ctest --test-dir "$build" --output-on-failure -j2
bash tools/compare-builds.sh build/fpps "$build/fpps"
