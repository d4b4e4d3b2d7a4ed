#!/usr/bin/env bash
# small_gicp (pip install small-gicp; point-to-point ICP on its KdTree, 1 and
# 2 threads) beside `fpps bench` (PCL and fpps cpu) on the very clouds the
# bench registers (it saves them: --save-pairs), in one run: frame i+1
# sampled to 4096 points against the whole frame i, or whole with --full, or
# the dense case with --dense; 1 m, at most 50 iterations, small_gicp's own
# stopping rule; per-frame latency with the tree build, median over repeats
# and then over pairs, as the bench reports it. With PLOT=FILE.svg, one bar
# chart of every engine, small_gicp beside fpps and PCL (fpps bench --from).
#   [PLOT=FILE.svg] bench/peers/small_gicp.sh DIR [--full | --dense] [--repeats N]
# Environment: PYTHON (with numpy and small_gicp), FPPS (default build/fpps).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
dir="$(cd "$1" && pwd)"
shift
full="" repeats=3
while [ $# -gt 0 ]; do
  case "$1" in
    --full | --dense) full="$1" ;;
    --repeats) repeats="$2"; shift ;;
    *) echo "unknown option $1"; exit 2 ;;
  esac
  shift
done
fpps="${FPPS:-$root/build/fpps}"
python="${PYTHON:-python3}"
"$python" -c "import numpy, small_gicp" 2>/dev/null ||
  { echo "needs numpy and small_gicp in $python: pip install small-gicp (or set PYTHON)"; exit 1; }
work="$(mktemp -d /tmp/fpps-small-gicp.XXXXXX)"
trap 'rm -rf "$work"' EXIT

echo "== fpps bench $dir --engines pcl,cpu $full --repeats $repeats"
"$fpps" bench "$dir" --engines pcl,cpu $full --repeats "$repeats" --json "$work/bench.json" \
  --save-pairs "$work/pairs" | grep -E "^\|"
echo "== small_gicp, the same pairs"
"$python" - "$work/pairs" "$work/bench.json" "$repeats" "$work/small_gicp.json" <<'PY'
import glob, json, os, statistics, sys, time
import numpy as np
import small_gicp

pairs, bench, repeats, records_out = sys.argv[1], json.load(open(sys.argv[2])), int(sys.argv[3]), sys.argv[4]
records = []  # in fpps bench --json's form, for fpps bench --from
ms_of = {(r["sequence"], r["engine"]): r["median_ms"] for r in bench}
read = lambda path: np.fromfile(path, dtype=np.float32).reshape(-1, 4)[:, :3].astype(np.float64)
print("| sequence | pairs | engine | median | iterations | fpps cpu faster by | PCL slower by |")
print("|---|---|---|---|---|---|---|")
for seq in sorted(os.listdir(pairs)):
    per_pair = {1: [], 2: []}
    iterations = {1: [], 2: []}
    for target_file in sorted(glob.glob(os.path.join(pairs, seq, "*_target.bin"))):
        target, source = read(target_file), read(target_file.replace("_target.bin", "_source.bin"))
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
        records.append({"engine": f"small_gicp ({threads} thread{'s' if threads > 1 else ''})", "sequence": seq,
                        "pairs": len(per_pair[threads]), "median_ms": ms, "min_ms": min(per_pair[threads]),
                        "max_ms": max(per_pair[threads]), "iterations_mean": statistics.mean(iterations[threads])})
        cpu, pcl = ms_of.get((seq, "cpu")), ms_of.get((seq, "pcl"))
        ratio = lambda a, b: f"{a / b:.2f}x" if a and b else "n/a"
        print(f"| {seq} | {len(per_pair[threads])} | small_gicp ({threads} thread{'s' if threads > 1 else ''}) "
              f"| {ms:.2f} | {statistics.mean(iterations[threads]):.1f} | {ratio(ms, cpu)} | {ratio(pcl, ms)} |")
json.dump(records, open(records_out, "w"), indent=2)
PY
if [ -n "${PLOT:-}" ]; then
  "$fpps" bench --from "$work/bench.json,$work/small_gicp.json" --plot "$PLOT" >/dev/null
  echo "plot written to $PLOT"
fi
