#!/usr/bin/env bash
# What the estimate's covariance is worth on real scans: KITTI seq 07's
# pairs (ground truth good to a few mm), the paper's protocol (4096 sampled
# source points), each cost. One Markdown row a pair: the error against the
# ground truth and the predicted standard deviation (fpps align --json's
# covariance), per axis in mm, and the axis the estimate fixes least.
#   bench/tables/covariance_kitti.sh   (FPPS: the tool; FPPS_DATA_DIR: the data, default ../shared/data)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
fpps="${FPPS:-$root/build/fpps}"
data="${FPPS_DATA_DIR:-$root/../shared/data}"
seq="$data/kitti/sequences/07"
work="$(mktemp -d /tmp/fpps-cov.XXXXXX)"
trap 'rm -rf "$work"' EXIT
echo "| pair | method | error x, y, z (mm) | predicted 1 sigma x, y, z (mm) | error / sigma, worst axis | least fixed along |"
echo "|---|---|---|---|---|---|"
for method in point-to-point point-to-plane; do
  for i in 0 1 2 3; do
    s=$(printf '%06d' $((i + 1))) t=$(printf '%06d' "$i")
    "$fpps" align --source "$seq/velodyne/$s.bin" --target "$seq/velodyne/$t.bin" --sample 4096 --seed 1 \
      --method "$method" --json >"$work/r.json"
    python3 - "$work/r.json" "$data/kitti/poses/07.txt" "$seq/calib.txt" "$i" "$method" <<'PY'
import json, math, sys
r = json.load(open(sys.argv[1]))
poses = [[float(w) for w in l.split()] for l in open(sys.argv[2]) if l.strip()]
tr = next([float(w) for w in l.split()[1:]] for l in open(sys.argv[3]) if l.startswith("Tr"))
i, method = int(sys.argv[4]), sys.argv[5]
def mat(w): return [w[0:4], w[4:8], w[8:12], [0.0, 0.0, 0.0, 1.0]]
def mul(a, b): return [[sum(a[r][k] * b[k][c] for k in range(4)) for c in range(4)] for r in range(4)]
def inv(m):  # rigid
    R = [[m[c][r] for c in range(3)] for r in range(3)]
    t = [-sum(R[r][k] * m[k][3] for k in range(3)) for r in range(3)]
    return [R[r] + [t[r]] for r in range(3)] + [[0.0, 0.0, 0.0, 1.0]]
Tr = mat(tr)
truth = mul(mul(mul(inv(Tr), inv(mat(poses[i]))), mat(poses[i + 1])), Tr)  # scan i+1 into scan i
T = [r["transformation"][4 * k:4 * k + 4] for k in range(4)]
d = mul(T, inv(truth))  # the error as a motion on the left, as the covariance's parameters
err = [1000 * d[k][3] for k in range(3)]
c = r["covariance"]
sd = [1000 * math.sqrt(c[7 * (3 + k)]) for k in range(3)]
w = r["weakest_translation"]
worst = max(abs(e) / s for e, s in zip(err, sd))
f = lambda v, p: ", ".join(f"{x:.{p}f}" for x in v)
print(f"| {i}-{i + 1} | {method} | {f(err, 1)} | {f(sd, 2)} | {worst:.0f} | {f(w, 2)} |")
PY
  done
done
