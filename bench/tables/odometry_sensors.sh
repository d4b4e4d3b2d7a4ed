#!/usr/bin/env bash
# fpps odometry's one default beside KISS-ICP and GenZ-ICP (their defaults) on every sequence
# there is: KITTI seq 07 and 00, the raw drive, livox_avia 00 and 01 (shared/data), and the
# simulated HDL-64E, VLP-16, OS-128 and rosette streets and the HDL-64E corridor (FRAMES
# frames, seed 1): one Markdown table by bench/peers/odometry_peers.py.
#   bench/tables/odometry_sensors.sh [FRAMES]   (default 100; FPPS: the tool, default build/fpps;
#   PYTHON: one with numpy, kiss-icp and genz-icp; DATA: shared/data, default ../shared/data;
#   PEERS: which peers, default KISS-ICP,GenZ-ICP; empty: fpps alone)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
fpps="${FPPS:-$root/build/fpps}"
data="${DATA:-${FPPS_DATA_DIR:-$root/../shared/data}}"
frames="${1:-100}"
work="$(mktemp -d /tmp/fpps-odometry-sensors.XXXXXX)"
trap 'rm -rf "$work"' EXIT
sequences=()
for s in "KITTI 07=kitti/sequences/07" "KITTI 00=kitti/sequences/00" "raw drive, 20 frames=kitti_raw_0005/sequences/00" \
         "livox_avia 00=livox_avia/sequences/00" "livox_avia 01=livox_avia/sequences/01"; do
  [ -d "$data/${s#*=}" ] && sequences+=("${s%%=*}=$data/${s#*=}")
done
for case in "hdl64 street HDL-64E" "vlp16 street VLP-16" "os128 street OS-128" "rosette street rosette" \
            "hdl64 corridor HDL-64E"; do
  set -- $case
  "$fpps" synth --out "$work/$1-$2" --frames "$frames" --sensor "$1" --scene "$2" --seed 1 >/dev/null
  sequences+=("$3 $2 (synthetic)=$work/$1-$2/sequences/00")
done
"${PYTHON:-python3}" "$root/bench/peers/odometry_peers.py" --fpps "$fpps" ${PEERS+--peers "$PEERS"} "${sequences[@]}"
