#!/usr/bin/env bash
# small_gicp (pip install small-gicp; point-to-point ICP on its KdTree, 1 and
# 2 threads) beside `fpps bench` (PCL and fpps cpu) on the same pairs in one
# run: frame i+1 sampled to 4096 points as fpps samples it (fpps's Python
# module), or whole with --full, against the whole frame i; 1 m, at most 50
# iterations, small_gicp's own stopping rule; per-frame latency with the tree
# build, median over repeats and then over pairs, as the bench reports it.
#   bench/peers/small_gicp.sh DIR [--full] [--repeats N]
# Environment: PYTHON (with fpps (pip install .) and small_gicp), FPPS (default build/fpps).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
dir="$(cd "$1" && pwd)"
shift
full="" repeats=3
while [ $# -gt 0 ]; do
  case "$1" in
    --full) full="--full" ;;
    --repeats) repeats="$2"; shift ;;
    *) echo "unknown option $1"; exit 2 ;;
  esac
  shift
done
fpps="${FPPS:-$root/build/fpps}"
python="${PYTHON:-python3}"
"$python" -c "import fpps, small_gicp" 2>/dev/null ||
  { echo "needs fpps's Python module and small_gicp in $python: pip install . small-gicp (or set PYTHON)"; exit 1; }
work="$(mktemp -d /tmp/fpps-small-gicp.XXXXXX)"
trap 'rm -rf "$work"' EXIT

echo "== fpps bench $dir --engines pcl,cpu $full --repeats $repeats"
"$fpps" bench "$dir" --engines pcl,cpu $full --repeats "$repeats" --json "$work/bench.json" | grep -E "^\|"
echo "== small_gicp, the same pairs"
"$python" - "$dir" "$work/bench.json" "$repeats" "$full" <<'PY'
import json, statistics, sys, time
import numpy as np
import fpps, small_gicp

root, bench, repeats, full = sys.argv[1], json.load(open(sys.argv[2])), int(sys.argv[3]), sys.argv[4] == "--full"
ms_of = {(r["sequence"], r["engine"]): r["median_ms"] for r in bench}
print("| sequence | pairs | engine | median | iterations | fpps cpu faster by | PCL slower by |")
print("|---|---|---|---|---|---|---|")
for d in fpps.find_sequences(root):
    seq = fpps.read_sequence(d, False)
    per_pair = {1: [], 2: []}
    iterations = {1: [], 2: []}
    for i in range(len(seq.scans) - 1):
        target = fpps.read_cloud(seq.scans[i]).astype(np.float64)
        nxt = fpps.read_cloud(seq.scans[i + 1])
        nxt = nxt[np.isfinite(nxt).all(axis=1)]
        source = (nxt if full else fpps.random_sample(nxt, 4096, i + 1)).astype(np.float64)
        for threads in (1, 2):
            runs = []
            for _ in range(repeats):
                start = time.perf_counter()
                tgt = small_gicp.PointCloud(target)
                tree = small_gicp.KdTree(tgt, num_threads=threads)
                result = small_gicp.align(tgt, small_gicp.PointCloud(source), tree, registration_type="ICP",
                                          max_correspondence_distance=1.0, num_threads=threads, max_iterations=50)
                runs.append(1e3 * (time.perf_counter() - start))
            per_pair[threads].append(statistics.median(runs))
            iterations[threads].append(result.iterations)
    for threads in (1, 2):
        ms = statistics.median(per_pair[threads])
        cpu, pcl = ms_of.get((seq.name, "cpu")), ms_of.get((seq.name, "pcl"))
        ratio = lambda a, b: f"{a / b:.2f}x" if a and b else "n/a"
        print(f"| {seq.name} | {len(per_pair[threads])} | small_gicp ({threads} thread{'s' if threads > 1 else ''}) "
              f"| {ms:.2f} | {statistics.mean(iterations[threads]):.1f} | {ratio(ms, cpu)} | {ratio(pcl, ms)} |")
PY
