#!/usr/bin/env bash
# Two builds of the fpps tool give the same answers bit for bit: align's
# transform and iterations (cpu and flann: point-to-point on KITTI seq 07 and
# the bunny, point-to-plane on seq 07) and odometry's trajectory (seq 07, the
# raw drive).
#   tools/compare-builds.sh FPPS_A FPPS_B      (data: FPPS_DATA_DIR or ../shared/data)
set -euo pipefail
a="$1" b="$2"
data="${FPPS_DATA_DIR:-$(cd "$(dirname "$0")/../.." && pwd)/shared/data}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
[ -d "$data/kitti" ] || { echo "compare-builds: no data at $data"; exit 1; }
answer() {  # the JSON's transform and iterations, nothing timed
  python3 -c 'import json, sys; r = json.load(sys.stdin); print(r["iterations"], repr(r["transformation"]))'
}
checks=0
for backend in cpu flann; do
  for case in "point-to-point kitti/sequences/07/velodyne/000001.bin kitti/sequences/07/velodyne/000000.bin" \
              "point-to-plane kitti/sequences/07/velodyne/000001.bin kitti/sequences/07/velodyne/000000.bin" \
              "point-to-point pcl/bun4.pcd pcl/bun0.pcd"; do
    set -- $case
    args=(align --source "$data/$2" --target "$data/$3" --backend "$backend" --method "$1" --sample 4096 --json)
    ra="$("$a" "${args[@]}" | answer)" rb="$("$b" "${args[@]}" | answer)"
    [ "$ra" = "$rb" ] || { echo "compare-builds: align $backend $1 $2 differs:"; echo " $ra"; echo " $rb"; exit 1; }
    checks=$((checks + 1))
  done
done
for seq in kitti/sequences/07 kitti_raw_0005/sequences/00; do
  "$a" odometry "$data/$seq" --backend cpu --poses "$work/a.txt" >/dev/null 2>&1
  "$b" odometry "$data/$seq" --backend cpu --poses "$work/b.txt" >/dev/null 2>&1
  cmp -s "$work/a.txt" "$work/b.txt" || { echo "compare-builds: odometry on $seq differs"; exit 1; }
  checks=$((checks + 1))
done
echo "compare-builds: $checks answers identical bit for bit ($a, $b)"
