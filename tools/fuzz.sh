#!/usr/bin/env bash
# Builds the reader fuzzers (clang-14, libFuzzer, ASan+UBSan) and runs each
# for FPPS_FUZZ_SECONDS (default 45) from seeds made of real files. A crash,
# leak, timeout or sanitizer report fails the script; the input that caused
# it is left in build-fuzz/ to become a regression test.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FPPS_FUZZ_SECONDS:-45}
data=${FPPS_DATA_DIR:-../shared/data}
build=build-fuzz
cmake -S fuzz -B "$build" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j2
seeds=$build/seeds
rm -rf "$seeds" && mkdir -p "$seeds"/{kitti_bin,pcd,ply,poses,calib,matrix,frame_stream}
# Real files where they exist (a KITTI scan cut to 4 KiB), and small made-up ones.
[ -f "$data/kitti/sequences/07/velodyne/000000.bin" ] && head -c 4096 "$data/kitti/sequences/07/velodyne/000000.bin" > "$seeds/kitti_bin/scan.bin"
[ -f "$data/pcl/bun0.pcd" ] && cp "$data/pcl/bun0.pcd" "$seeds/pcd/"
[ -f "$data/kitti/poses/07.txt" ] && cp "$data/kitti/poses/07.txt" "$seeds/poses/"
[ -f "$data/kitti/sequences/00/calib.txt" ] && cp "$data/kitti/sequences/00/calib.txt" "$seeds/calib/"
[ -f "$data/kitti/sequences/00/times.txt" ] && cp "$data/kitti/sequences/00/times.txt" "$seeds/calib/"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n\0\0\200?\0\0\0@\0\0@@' > "$seeds/pcd/binary.pcd"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary_compressed\n\015\0\0\0\014\0\0\0\013\0\0\200?\0\0\0@\0\0@@' > "$seeds/pcd/compressed.pcd"
printf 'VERSION 0.7\nFIELDS x y z t\nSIZE 4 4 4 4\nTYPE F F F U\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 100\n4 5 6 90000\n' > "$seeds/pcd/times.pcd"
printf 'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n' > "$seeds/ply/ascii.ply"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\200?\0\0\0@\0\0@@' > "$seeds/ply/binary.ply"
printf '1 0 0 0.5\n0 1 0 0\n0 0 1 0\n' > "$seeds/matrix/init.txt"
# A frame stream of two frames, one point each, the second with its time.
printf 'FPPSFS01\2\0\0\0\0\0\0\0\1\0\0\0s\1\0\0\0\0\0\0\0\1\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\200?\0\0\0@\0\0@@\2\0\0\0\0\0\0\0\1\0\0\0\0\0\0\0\1\0\0\0\0\0\0\0\0\0\200?\0\0\0@\0\0@@\315\314\314=' > "$seeds/frame_stream/two.fpps"
status=0
for reader in kitti_bin pcd ply poses calib matrix frame_stream; do
  corpus=$build/corpus_$reader
  mkdir -p "$corpus"
  echo "fuzz: $reader for ${seconds}s"
  if ! (cd "$build" && ./fuzz_$reader -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
          -print_final_stats=1 "../$corpus" "../$seeds/$reader" 2>&1 | tail -n 12); then
    echo "fuzz: $reader FAILED (crash input left in $build/)"
    status=1
  fi
done
exit $status
