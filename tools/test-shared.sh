#!/usr/bin/env bash
# A shared-library build (libfpps.so with a versioned soname), installed and
# used by the same consumers as the static one (tools/test-install.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-shared
cmake -S . -B "$build" -DBUILD_SHARED_LIBS=ON -DFPPS_BUILD_TESTS=OFF -DFPPS_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j2
soname=$(objdump -p "$build"/src/libfpps.so | awk '/SONAME/ { print $2 }')
version=$(sed -n 's/^project(fpps VERSION \([0-9]*\)\.\([0-9]*\).*/\1.\2/p' CMakeLists.txt)
[ "$soname" = "libfpps.so.$version" ] || { echo "soname '$soname', expected libfpps.so.$version"; exit 1; }
echo "soname $soname"
bash tools/test-install.sh "$build"
