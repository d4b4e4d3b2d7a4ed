#!/usr/bin/env bash
# Localization against a large prior map: a simulated 300-frame drive (fpps
# synth, 225 m), a map of its even frames at their true poses in small voxels
# (over 5 M points), its odd frames localized on each backend, whole and in
# 100 m tiles. One Markdown row each: map points, time per frame (median;
# the first frame, which prepares the map), process memory, error against
# the truth, and whether the poses equal the cpu backend's bit for bit.
#   bench/tables/localize_large_map.sh [VOXEL] [BACKENDS]   (default 0.04, "cpu opencl"; FPPS: the tool)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
fpps="${FPPS:-$root/build/fpps}"
voxel="${1:-0.04}"
backends="${2:-cpu opencl}"
work="$(mktemp -d /tmp/fpps-bigmap.XXXXXX)"
trap 'rm -rf "$work"' EXIT
"$fpps" synth --out "$work/drive" --frames 300 --seed 4 >/dev/null
seq="$work/drive/sequences/00"
poses="$work/drive/poses/00.txt"
start=$(date +%s.%N)
"$fpps" map "$seq" --poses "$poses" --every 2 --voxel "$voxel" --out "$work/map.pcd" >"$work/map.txt"
built=$(echo "$(date +%s.%N) - $start" | bc)
"$fpps" map "$seq" --poses "$poses" --every 2 --voxel "$voxel" --out "$work/tiles" --tile-size 100 >/dev/null
points=$(sed -nE 's/.*\), ([0-9]+) points in.*/\1/p' "$work/map.txt")
# Frame 1's true pose (the map's frame is frame 0's Velodyne; synth's Tr is KITTI's): from the pose file.
python3 - "$poses" "$seq/calib.txt" >"$work/init.txt" <<'PY'
import sys
def mat(words):
    m = [[float(w) for w in words[r * 4:r * 4 + 4]] for r in range(3)] + [[0, 0, 0, 1]]
    return m
def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
def inv(m):  # rigid
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(r[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0, 0, 0, 1]]
lines = open(sys.argv[1]).read().split("\n")
tr = next(l.split()[1:] for l in open(sys.argv[2]) if l.startswith("Tr:"))
T = mat(tr)
P0, P1 = mat(lines[0].split()), mat(lines[1].split())
V1 = mul(mul(mul(inv(T), inv(P0)), P1), T)
print(" ".join(f"{x:.17g}" for row in V1[:3] for x in row))
PY
echo "map: $points points in $voxel m voxels, built in ${built%???????} s (150 scans)"
echo ""
echo "| map | backend | time per frame, median (first) | process memory | frames lost | 3D error median / max | poses = cpu's |"
echo "|---|---|---|---|---|---|---|"
for map in map.pcd tiles; do
  for b in $backends; do
    /usr/bin/time -f "%M" -o "$work/rss" "$fpps" localize "$seq" --map "$work/$map" --init "$work/init.txt" \
      --frames 1:299 --every 2 --backend "$b" --poses "$work/$map-$b.txt" --csv "$work/$map-$b.csv" \
      >"$work/out" 2>"$work/err" || true
    median=$(sed -nE 's/.*median ([0-9.]+) ms.*/\1/p' "$work/out")
    first=$(awk -F, 'NR==2{printf "%.0f", $7}' "$work/$map-$b.csv")
    lost=$(sed -nE 's/.*, ([0-9]+) lost.*/\1/p' "$work/out")
    err=$(python3 - "$work/$map-$b.txt" "$poses" "$seq/calib.txt" <<'PY'
import sys, math
def mat(w):
    return [[float(x) for x in w[r * 4:r * 4 + 4]] for r in range(3)] + [[0, 0, 0, 1]]
def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
def inv(m):
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(r[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0, 0, 0, 1]]
est = [mat(l.split()) for l in open(sys.argv[1]) if l.strip()]
P = [mat(l.split()) for l in open(sys.argv[2]) if l.strip()]
T = mat(next(l.split()[1:] for l in open(sys.argv[3]) if l.startswith("Tr:")))
V = [mul(mul(mul(inv(T), inv(P[0])), p), T) for p in P][1::2]
e = sorted(math.dist([a[i][3] for i in range(3)], [b[i][3] for i in range(3)]) * 1000 for a, b in zip(est, V))
print(f"{e[len(e) // 2]:.1f} / {e[-1]:.1f} mm" if e else "n/a")
PY
)
    same=$([ "$b" = cpu ] && echo "(itself)" || (cmp -s "$work/$map-$b.txt" "$work/$map-cpu.txt" && echo yes || echo NO))
    echo "| ${map%.pcd} | $b | ${median:-n/a} ms ($first ms) | $(( $(cat "$work/rss") / 1024 )) MB | ${lost:-n/a} of 150 | $err | $same |"
  done
done
