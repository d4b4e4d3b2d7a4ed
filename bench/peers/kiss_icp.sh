#!/usr/bin/env bash
# KISS-ICP (pip install kiss-icp; its default config) and fpps odometry on the
# same KITTI-layout sequence, one after the other on this machine, each
# evaluated by `fpps eval` against the sequence's ground truth (and by evo's
# scale-aligned ATE where evo is installed): one Markdown table, a row per
# fpps configuration and one for KISS-ICP; with PLOT=FILE.svg the first fpps
# configuration, KISS-ICP and the ground truth in one plot. KISS-ICP's
# Velodyne poses are moved into the camera frame with calib.txt's Tr (as
# fpps's are).
#   [PLOT=FILE.svg] bench/peers/kiss_icp.sh SEQUENCE_DIR [fpps options] [-- fpps options ...]
# Each `--` starts another fpps configuration (none given: the default).
# Environment: KISS_ICP (default: kiss_icp_pipeline on PATH), PYTHON (with
# numpy; evo_ape beside it or on PATH), FPPS (default: build/fpps).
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

configs=() current=""
for a in "$@"; do
  if [ "$a" = "--" ]; then configs+=("$current"); current=""; else current="${current:+$current }$a"; fi
done
configs+=("$current")
rows=()
for k in "${!configs[@]}"; do
  # shellcheck disable=SC2086  # a configuration is a list of options
  "$fpps" odometry "$seq" ${configs[$k]} --poses "$work/fpps$k.txt" >"$work/fpps$k.log" 2>/dev/null ||
    { cat "$work/fpps$k.log"; exit 1; }
  rows+=("fpps ${configs[$k]:-(default)}" "$work/fpps$k.txt" "$work/fpps$k.log")
done
version="$("$python" -c 'import kiss_icp; print(kiss_icp.__version__)' 2>/dev/null || echo '?')"
(cd "$work" && "$kiss" "$seq/velodyne" >"$work/kiss.log" 2>&1) || { cat "$work/kiss.log"; exit 1; }
velo=$(find "$work/results" -name '*_poses_kitti.txt' | head -1)
evo="$(dirname "$(command -v "$python")")/evo_ape"
[ -x "$evo" ] || evo="$(command -v evo_ape || true)"
"$python" - "$velo" "$seq/calib.txt" "$gt" "$work" "$fpps" "$evo" "KISS-ICP $version" "${PLOT:-}" "${rows[@]}" <<'PY'
import re, subprocess, sys
import numpy as np
velo, calib, gt, work, fpps, evo, kiss_name, plot = sys.argv[1:9]
rows = [sys.argv[9 + i:12 + i] for i in range(0, len(sys.argv) - 9, 3)]
V = np.loadtxt(velo).reshape(-1, 3, 4)
V = np.concatenate([V, np.tile([0, 0, 0, 1.0], (len(V), 1, 1))], axis=1)
Tr = np.eye(4)
for line in open(calib):
    if line.startswith("Tr:"):
        Tr[:3, :] = np.array(line.split()[1:], float).reshape(3, 4)
P0 = np.eye(4)
P0[:3, :] = np.loadtxt(gt, max_rows=1).reshape(3, 4)
cam = [P0 @ Tr @ v @ np.linalg.inv(Tr) for v in V]
np.savetxt(f"{work}/kiss.txt", np.array([c[:3, :].ravel() for c in cam]), fmt="%.9e")


def find(pattern, text, unit=""):
    m = re.search(pattern, text)
    return f"{float(m.group(1)):.3g}{unit}" if m else "n/a"


def row(name, poses, ms):
    out = subprocess.run([fpps, "eval", "--poses", poses, "--gt", gt], capture_output=True, text=True, check=True).stdout
    aligned = "n/a (pip install evo)"
    if evo:
        e = subprocess.run([evo, "kitti", gt, poses, "--align", "--correct_scale"], capture_output=True, text=True)
        aligned = find(r"rmse\s+([0-9.eE+-]+)", e.stdout, " m")
    print(f"| {name} | {find(r'translation ([0-9.eE+-]+) %', out, ' %')} | "
          f"{find(r'rotation ([0-9.eE+-]+) deg/m', out, ' °/m')} | {find(r'error [(]RMSE[)] ([0-9.eE+-]+) m', out, ' m')} "
          f"| {aligned} | {ms} |")


print("| | drift | rotation | ATE | ATE, scale aligned (evo) | ms / frame |")
print("|---|---|---|---|---|---|")
for name, poses, log in rows:
    row(name.replace("|", "\\|"), poses, find(r"latency per frame: mean ([0-9.]+) ms", open(log).read()))
row(kiss_name, f"{work}/kiss.txt", find(r"Average Runtime[^0-9]*([0-9.]+)", open(f"{work}/kiss.log").read()) + " (its own)")
if plot:
    subprocess.run([fpps, "eval", "--gt", gt, "--poses", rows[0][1], "--name", "fpps", "--poses", f"{work}/kiss.txt",
                    "--name", kiss_name, "--plot", plot], check=True, capture_output=True)
    print(f"\nplot written to {plot}")
PY
