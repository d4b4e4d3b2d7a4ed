#!/usr/bin/env bash
# The installed package as a user meets it: installs BUILD_DIR (already built)
# into a temporary prefix, then builds and runs examples/ against it with
# find_package(fpps) (CMake) and with pkg-config (a plain Makefile), and
# compiles each installed header on its own. The consumers must give the
# library's own answer (the build tree's `fpps align`), on every backend the
# build has, and again after the prefix is moved. The PCL drop-in example,
# built both as PCL's program and switched to fpps, must print PCL's result
# on the bunny pair. Prints "install-ok" at the end.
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

seq07="$data/kitti/sequences/07"
kitti="$seq07/velodyne"
if [ ! -f "$kitti/000001.bin" ]; then  # a user's clone: the consumers run on the synthetic scans instead
  [ "${FPPS_REQUIRE_DATA:-0}" = "1" ] && { echo "test-install: no KITTI seq 07 under $data (FPPS_REQUIRE_DATA=1)"; exit 1; }
  echo "test-install: no KITTI seq 07 under $data: the consumers run on synthetic scans"
  "$build/fpps" synth --out "$work/synth" --frames 4 --seed 1 >/dev/null
  seq07="$work/synth/sequences/00"
  kitti="$seq07/velodyne"
fi
# The library's own answer: the build tree's tool, the example's settings.
"$build/fpps" align --source "$kitti/000001.bin" --target "$kitti/000000.bin" --sample 4096 --seed 1 --json \
  --backend cpu >"$work/library.json"
same_as_library() {  # the 4x4 printed by align_files against the JSON's, to its 9 digits
  python3 - "$work/library.json" "$1" <<'PY'
import json, sys
want = json.load(open(sys.argv[1]))["transformation"]
lines = open(sys.argv[2]).read().split("\n")
got = [float(x) for line in lines[1:5] for x in line.split()]
assert len(got) == 16, f"{sys.argv[2]}: no 4x4 transform in {lines}"
bad = [(g, w) for g, w in zip(got, want) if abs(g - w) > 1e-7 * max(1.0, abs(w))]
assert not bad, f"{sys.argv[2]}: differs from the library's answer: {bad}"
PY
}
"$build/fpps" devices >"$work/devices.txt"  # its first line lists the backends built
backends="cpu flann"
if head -1 "$work/devices.txt" | grep -qw opencl; then backends="$backends opencl"; fi
for b in $backends; do
  "$work/cmake/align_files" "$kitti/000001.bin" "$kitti/000000.bin" "$b" >"$work/cmake.$b.out"
  head -1 "$work/cmake.$b.out"
  grep -q "^backend $b," "$work/cmake.$b.out" || { echo "align_files ran no $b backend"; exit 1; }
  same_as_library "$work/cmake.$b.out"
done
"$work/cmake/odometry_loop" "$seq07" 3 | tail -1

mkdir -p "$work/pc"
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" make -s -C "$work/pc" -f "$root/examples/pkg-config/Makefile" \
  EXAMPLES="$root/examples"
LD_LIBRARY_PATH="$prefix/lib" "$work/pc/align_files" "$kitti/000001.bin" "$kitti/000000.bin" cpu >"$work/pc.out"
cmp "$work/cmake.cpu.out" "$work/pc.out"  # the same program, the same answer

# Each installed header compiles alone in a consumer (PCL's headers for the drop-in's).
cflags="$(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags fpps)"
pcl_cflags="$(pkg-config --cflags pcl_registration 2>/dev/null || true)"
headers=0 skipped=""
for h in $(cd "$prefix/include" && find fpps -name '*.h' | sort); do
  extra=""
  case "$h" in fpps/pcl*) [ -n "$pcl_cflags" ] || { skipped="$skipped $h"; continue; }; extra="$pcl_cflags" ;; esac
  echo "#include <$h>" | g++ -std=c++17 -fsyntax-only $cflags $extra -x c++ - ||
    { echo "installed header $h does not compile on its own"; exit 1; }
  headers=$((headers + 1))
done
echo "installed headers compiled alone: $headers${skipped:+ (no PCL here for:$skipped)}"
if [ -n "$skipped" ] && [ "${FPPS_REQUIRE_PCL:-0}" = "1" ]; then echo "PCL's headers missing"; exit 1; fi


b0="$data/pcl/bun0.pcd" b4="$data/pcl/bun4.pcd"
if [ -x "$work/cmake/register_fpps" ] && [ ! -f "$b0" ]; then
  [ "${FPPS_REQUIRE_DATA:-0}" = "1" ] && { echo "test-install: no PCL bunny under $data (FPPS_REQUIRE_DATA=1)"; exit 1; }
  echo "test-install: no PCL bunny under $data: the PCL drop-in comparison skipped"
elif [ -x "$work/cmake/register_fpps" ]; then
  "$work/cmake/register_pcl" "$b4" "$b0" >"$work/pcl.out"
  "$work/cmake/register_fpps" "$b4" "$b0" >"$work/fpps.out"
  paste "$work/pcl.out" "$work/fpps.out"
  for out in pcl fpps; do  # an empty or cut output compares equal to nothing
    [ "$(wc -l <"$work/$out.out")" -eq 7 ] && grep -q '^converged 1$' "$work/$out.out" ||
      { echo "register_$out printed no full result"; exit 1; }
  done
  # Every number within the parity tolerance (1e-4), converged alike.
  awk 'NR == FNR { for (i = 1; i <= NF; i++) a[FNR, i] = $i; next }
       { for (i = 1; i <= NF; i++) if ($i ~ /^-?[0-9.e+-]+$/) { d = $i - a[FNR, i]; if (d > 1e-4 || d < -1e-4) bad = 1 }
                                   else if ($i != a[FNR, i]) bad = 1 }
       END { exit bad }' "$work/pcl.out" "$work/fpps.out" || { echo "drop-in differs from PCL"; exit 1; }
  echo "pcl drop-in: same result as PCL"
elif [ "${FPPS_REQUIRE_PCL:-0}" = "1" ]; then
  echo "PCL drop-in example not built (PCL missing)"; exit 1
fi

# Relocatable: the prefix moved, the consumers configured and run again (last:
# the programs built above, linked to a shared libfpps, point at the old prefix).
mv "$prefix" "$work/moved"
prefix="$work/moved"
cmake -S "$root/examples" -B "$work/cmake-moved" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  >"$work/configure-moved.log" || { cat "$work/configure-moved.log"; exit 1; }
cmake --build "$work/cmake-moved" -j2 --target align_files >"$work/build-moved.log" ||
  { cat "$work/build-moved.log"; exit 1; }
for b in $backends; do  # opencl: the kernel sources found where the package now is
  "$work/cmake-moved/align_files" "$kitti/000001.bin" "$kitti/000000.bin" "$b" >"$work/moved.$b.out"
  cmp "$work/cmake.$b.out" "$work/moved.$b.out"
done
mkdir -p "$work/pc-moved"
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" make -s -C "$work/pc-moved" -f "$root/examples/pkg-config/Makefile" \
  EXAMPLES="$root/examples"
LD_LIBRARY_PATH="$prefix/lib" "$work/pc-moved/align_files" "$kitti/000001.bin" "$kitti/000000.bin" cpu \
  >"$work/pc-moved.out"
cmp "$work/cmake.cpu.out" "$work/pc-moved.out"
"$prefix/bin/fpps" align --json >/dev/null
echo "prefix moved: the same answers"
echo install-ok
