#!/usr/bin/env bash
# Default odometry on the simulated sensors and places (fpps synth), one
# Markdown row each: drift, rotation, ATE, time per frame, and how many frames
# the odometry reported as weakly constrained.
#   bench/tables/synthetic_sensors.sh [FRAMES]   (default 100; FPPS: the tool, default build/fpps)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
fpps="${FPPS:-$root/build/fpps}"
frames="${1:-100}"
work="$(mktemp -d /tmp/fpps-sensors.XXXXXX)"
trap 'rm -rf "$work"' EXIT
echo "| sensor, scene | drift 10-50 m | rotation | ATE | ms / frame | weakly constrained frames |"
echo "|---|---|---|---|---|---|"
for case in "hdl64 street HDL-64E" "vlp16 street VLP-16" "os128 street OS-128" "hdl64 corridor HDL-64E" \
            "os128 corridor OS-128"; do
  set -- $case
  "$fpps" synth --out "$work/$1-$2" --frames "$frames" --sensor "$1" --scene "$2" --seed 1 >/dev/null
  "$fpps" odometry "$work/$1-$2/sequences/00" >"$work/out" 2>"$work/err"
  # value PATTERN: the number PATTERN's group captures in the summary, three significant digits
  value() { sed -nE "s|.*$1.*|\1|p" "$work/out" | head -1 | xargs -r printf "%.3g"; }
  drift=$(value "translation ([0-9][0-9.e+-]*) %")
  rotation=$(value "rotation ([0-9][0-9.e+-]*) deg/m")
  ate=$(value "error \(RMSE\) ([0-9][0-9.e+-]*) m")
  ms=$(value "latency per frame: mean ([0-9][0-9.e+-]*) ms")
  weak=$(sed -nE "s/.*warning: ([0-9]+ of [0-9]+) frames weakly.*/\1/p" "$work/err" | head -1)
  echo "| $3, $2 | ${drift:-n/a} % | ${rotation:-n/a} °/m | ${ate:-n/a} m | ${ms:-n/a} | ${weak:-0 of $((frames - 1))} |"
done
