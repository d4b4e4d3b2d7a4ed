#!/usr/bin/env bash
# Odometry's default (point-to-plane) against --method gicp, everything else
# the default (local map, constant velocity), one Markdown row each: the
# raw drive's frames in ../shared/data (or DIR), and simulated HDL-64E and
# VLP-16 streets (fpps synth, seed 1). Drift where the path is long enough,
# ATE, per-frame error, time per frame and the map's share of it.
#   bench/tables/odometry_methods.sh [FRAMES] [DIR]   (FRAMES: synthetic, default 100; FPPS: the tool)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
fpps="${FPPS:-$root/build/fpps}"
frames="${1:-100}"
drive="${2:-${FPPS_DATA_DIR:-$root/../shared/data}/kitti_raw_0005/sequences/00}"
work="$(mktemp -d /tmp/fpps-methods.XXXXXX)"
trap 'rm -rf "$work"' EXIT
"$fpps" synth --out "$work/hdl64" --frames "$frames" --sensor hdl64 --scene street --seed 1 >/dev/null
"$fpps" synth --out "$work/vlp16" --frames "$frames" --sensor vlp16 --scene street --seed 1 >/dev/null
echo "| data | method | drift | ATE | per-frame error | ms / frame | of it the map |"
echo "|---|---|---|---|---|---|---|"
for case in "$drive|raw drive (in shared/data)" "$work/hdl64/sequences/00|HDL-64E street (synthetic)" \
            "$work/vlp16/sequences/00|VLP-16 street (synthetic)"; do
  dir="${case%%|*}" name="${case#*|}"
  for method in point-to-plane gicp; do
    "$fpps" odometry "$dir" --method "$method" >"$work/out" 2>/dev/null
    value() { sed -nE "s|.*$1.*|\1|p" "$work/out" | head -1 | xargs -r printf "%.3g"; }
    drift=$(value "translation ([0-9][0-9.e+-]*) %")
    ate=$(value "error \(RMSE\) ([0-9][0-9.e+-]*) m")
    rpe_m=$(value "relative pose error per frame: mean ([0-9][0-9.e+-]*) m")
    rpe_deg=$(value "relative pose error per frame: mean [0-9.e+-]* m, ([0-9][0-9.e+-]*) deg")
    ms=$(value "latency per frame: mean ([0-9][0-9.e+-]*) ms")
    map=$(value "of it the map \(update \+ grid build\) ([0-9][0-9.e+-]*) ms")
    [ -n "$drift" ] && drift="$drift %"
    echo "| $name | $method | ${drift:-n/a} | ${ate:-n/a} m | ${rpe_m:-n/a} m, ${rpe_deg:-n/a}° | ${ms:-n/a} | ${map:-n/a} |"
  done
done
