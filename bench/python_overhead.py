"""The Python call's overhead against the same calls from C++, at the paper's workload.

    python bench/python_overhead.py [SEQUENCE_DIR] [--repeats 5] [--cpp build/fpps_align_call]

Per pair (frame i+1 sampled to 4096 points against full frame i), median over
pairs and repeats: the wall time of fpps.IterativeClosestPoint.set_target +
align in Python, against build/fpps_align_call doing the same from C++
(setInputTarget, setInputSource, align, the inlier RMSE), run alternately.
Also printed: the C++ align alone, timed inside the Python call (time_ms).
"""
import argparse
import pathlib
import statistics
import subprocess
import time

import fpps

p = argparse.ArgumentParser()
p.add_argument("sequence", nargs="?", default=str(pathlib.Path(__file__).resolve().parents[2] / "shared" / "data" /
                                                  "kitti" / "sequences" / "00"))
p.add_argument("--repeats", type=int, default=3)
p.add_argument("--rounds", type=int, default=5)
p.add_argument("--cpp", default=str(pathlib.Path(__file__).resolve().parents[1] / "build" / "fpps_align_call"))
a = p.parse_args()
seq = fpps.read_sequence(a.sequence)
pairs = [(fpps.read_cloud(seq.scans[i]), fpps.random_sample(fpps.read_cloud(seq.scans[i + 1]), 4096, 1))
         for i in range(len(seq.scans) - 1)]
icp = fpps.IterativeClosestPoint("cpu")


def python_round():
    walls, cores = [], []
    for target, source in pairs:
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            icp.set_target(target)
            r = icp.align(source)
            walls.append(1e3 * (time.perf_counter() - t0))
            cores.append(r.time_ms)
    return statistics.median(walls), statistics.median(cores)


def cpp_round():
    out = subprocess.run([a.cpp, a.sequence, str(a.repeats)], check=True, capture_output=True, text=True).stdout
    return float(out)


rows = []
for _ in range(a.rounds):  # alternate, so both see the same machine
    (w, c), x = python_round(), cpp_round()
    rows.append((w, x, c))
    print(f"Python call {w:6.2f} ms   the same calls from C++ {x:6.2f} ms   ({100 * (w - x) / x:+5.1f} %)   "
          f"C++ align alone {c:6.2f} ms")
ratio = statistics.median(w / x for w, x, _ in rows)
print(f"{len(pairs)} pairs x {a.repeats} x {a.rounds} rounds: median overhead {100 * (ratio - 1):+.1f} % per frame")
