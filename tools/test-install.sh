#!/usr/bin/env bash
# The installed package as a user meets it: installs BUILD_DIR (already built)
# into a temporary prefix, then builds and runs examples/ against it with
# find_package(fpps) (CMake) and with pkg-config (a plain Makefile). The PCL
# drop-in example, built both as PCL's program and switched to fpps, must
# print PCL's result on the bunny pair. Prints "install-ok" at the end.
#   tools/test-install.sh BUILD_DIR [DATA_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "$1" && pwd)"
data="${FPPS_DATA_DIR:-${2:-$root/../shared/data}}"
work="$(mktemp -d /tmp/fpps-install.XXXXXX)"
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"

cmake --install "$build" --prefix "$prefix" >/dev/null
test -x "$prefix/bin/fpps"
"$prefix/bin/fpps" align --json >/dev/null  # the installed tool runs

cmake -S "$root/examples" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >"$work/configure.log" ||
  { cat "$work/configure.log"; exit 1; }
cmake --build "$work/cmake" -j2 >"$work/build.log" || { cat "$work/build.log"; exit 1; }

kitti="$data/kitti/sequences/07/velodyne"
"$work/cmake/align_files" "$kitti/000001.bin" "$kitti/000000.bin" cpu | tee "$work/cmake.out"
"$work/cmake/odometry_loop" "$data/kitti/sequences/07" 3 | tail -1

mkdir -p "$work/pc"
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" make -s -C "$work/pc" -f "$root/examples/pkg-config/Makefile" \
  EXAMPLES="$root/examples"
LD_LIBRARY_PATH="$prefix/lib" "$work/pc/align_files" "$kitti/000001.bin" "$kitti/000000.bin" cpu >"$work/pc.out"
cmp "$work/cmake.out" "$work/pc.out"  # the same program, the same answer

if [ -x "$work/cmake/register_fpps" ]; then
  b0="$data/pcl/bun0.pcd" b4="$data/pcl/bun4.pcd"
  "$work/cmake/register_pcl" "$b4" "$b0" >"$work/pcl.out"
  "$work/cmake/register_fpps" "$b4" "$b0" >"$work/fpps.out"
  paste "$work/pcl.out" "$work/fpps.out"
  # Every number within the parity tolerance (1e-4), converged alike.
  awk 'NR == FNR { for (i = 1; i <= NF; i++) a[FNR, i] = $i; next }
       { for (i = 1; i <= NF; i++) if ($i ~ /^-?[0-9.e+-]+$/) { d = $i - a[FNR, i]; if (d > 1e-4 || d < -1e-4) bad = 1 }
                                   else if ($i != a[FNR, i]) bad = 1 }
       END { exit bad }' "$work/pcl.out" "$work/fpps.out" || { echo "drop-in differs from PCL"; exit 1; }
  echo "pcl drop-in: same result as PCL"
elif [ "${FPPS_REQUIRE_PCL:-0}" = "1" ]; then
  echo "PCL drop-in example not built (PCL missing)"; exit 1
fi
echo install-ok
