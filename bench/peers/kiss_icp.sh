#!/usr/bin/env bash
# KISS-ICP (pip install kiss-icp; its default config) and fpps odometry on the
# same KITTI-layout sequence, one after the other on this machine, each
# evaluated by `fpps eval` against the sequence's ground truth: one command,
# both rows. KISS-ICP's Velodyne poses are moved into the camera frame with
# calib.txt's Tr (as fpps's are).
#   bench/peers/kiss_icp.sh SEQUENCE_DIR [fpps odometry options...]
# Environment: KISS_ICP (default: kiss_icp_pipeline on PATH), PYTHON (with
# numpy; evo_ape beside it or on PATH for the scale-aligned ATE), FPPS (default: build/fpps).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
seq="$(cd "$1" && pwd)"; shift
fpps="${FPPS:-$root/build/fpps}"
kiss="${KISS_ICP:-kiss_icp_pipeline}"
python="${PYTHON:-python3}"
name="$(basename "$seq")"
gt="$seq/../../poses/$name.txt"
[ -f "$gt" ] || { echo "no ground truth at $gt"; exit 1; }
command -v "$kiss" >/dev/null || { echo "KISS-ICP not found: pip install kiss-icp (or set KISS_ICP)"; exit 1; }
work="$(mktemp -d /tmp/fpps-kiss.XXXXXX)"
trap 'rm -rf "$work"' EXIT

echo "== fpps odometry $* (this machine)"
"$fpps" odometry "$seq" "$@" --poses "$work/fpps.txt" 2>/dev/null | grep -E "^(odometry|latency|KITTI|absolute)"

echo "== KISS-ICP $("$python" -c 'import kiss_icp; print(kiss_icp.__version__)' 2>/dev/null || echo '?'), default config"
(cd "$work" && "$kiss" "$seq/velodyne" >"$work/kiss.log" 2>&1) || { cat "$work/kiss.log"; exit 1; }
runtime=$(grep -E "Average Runtime" "$work/kiss.log" | grep -oE "[0-9.]+ +ms" | head -1 || true)
echo "latency per frame: ${runtime:-?} (KISS-ICP's own average)"
velo=$(find "$work/results" -name '*_poses_kitti.txt' | head -1)
"$python" - "$velo" "$seq/calib.txt" "$gt" "$work/kiss_cam.txt" <<'PY'
import sys
import numpy as np
velo, calib, gt, out = sys.argv[1:]
V = np.loadtxt(velo).reshape(-1, 3, 4)
V = np.concatenate([V, np.tile([0, 0, 0, 1.0], (len(V), 1, 1))], axis=1)
Tr = np.eye(4)
for line in open(calib):
    if line.startswith("Tr:"):
        Tr[:3, :] = np.array(line.split()[1:], float).reshape(3, 4)
P0 = np.eye(4)
P0[:3, :] = np.loadtxt(gt, max_rows=1).reshape(3, 4)
cam = [P0 @ Tr @ v @ np.linalg.inv(Tr) for v in V]
np.savetxt(out, np.array([c[:3, :].ravel() for c in cam]), fmt="%.9e")
PY
"$fpps" eval --poses "$work/kiss_cam.txt" --gt "$gt" | grep -E "^(KITTI|absolute)"
evo="$(dirname "$(command -v "$python")")/evo_ape"
command -v "$evo" >/dev/null || evo=evo_ape
if command -v "$evo" >/dev/null; then
  for who in fpps kiss_cam; do
    echo -n "$who: ATE after scale alignment (evo_ape --align --correct_scale):"
    "$evo" kitti "$gt" "$work/$who.txt" --align --correct_scale 2>/dev/null | grep -E "rmse" | tr -s ' \t' ' '
  done
else
  echo "evo not found (pip install evo): no scale-aligned ATE"
fi
