"""A fleet's drives: fpps.Odometry mapped over many sequences as Ray tasks.

    python ray_odometry.py DIR [DIR ...] [--address auto] [--frames N]

Each DIR is a KITTI sequence folder, or a dataset root holding sequences/NN.
Every sequence runs as one Ray task (one CPU each); the trajectories and the
metrics are gathered here. The same code runs on a Ray cluster: pass
--address of its head (default: a local Ray instance).
"""
import argparse
import sys

import numpy as np
import ray

import fpps


@ray.remote(num_cpus=1)
def run_sequence(path, frames, backend):
    seq = fpps.read_sequence(path)
    scans = seq.scans[:frames] if frames else seq.scans
    odometry = fpps.Odometry(backend, threads=1)  # one core per task: Ray spreads the tasks
    for scan in scans:
        odometry.register(fpps.read_cloud(scan))
    out = {"sequence": path, "frames": len(scans), "poses": odometry.poses,
           "ms_per_frame": float(np.mean(odometry.latencies_ms))}
    if seq.ground_truth is not None:
        gt = seq.ground_truth[: len(scans)]
        out.update(fpps.evaluate(fpps.to_camera_poses(odometry.poses, seq.velo_to_cam, gt[0]), gt))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dirs", nargs="+")
    p.add_argument("--address", default=None, help="a Ray cluster's address (default: start a local instance)")
    p.add_argument("--frames", type=int, default=0)
    p.add_argument("--backend", default="cpu")
    a = p.parse_args(argv)
    sequences = [s for d in a.dirs for s in fpps.find_sequences(d)]
    ray.init(address=a.address, include_dashboard=False, log_to_driver=False)
    try:
        results = ray.get([run_sequence.remote(s, a.frames, a.backend) for s in sequences])
    finally:
        ray.shutdown()
    print(f"{'sequence':60s} {'frames':>6s} {'ms/frame':>9s} {'drift %':>8s} {'ATE m':>7s}")
    for r in results:
        drift = "n/a" if r.get("translation_percent") is None else f"{r['translation_percent']:.2f}"
        ate = f"{r['ate_m']:.3f}" if "ate_m" in r else "n/a"
        print(f"{r['sequence'][-60:]:60s} {r['frames']:6d} {r['ms_per_frame']:9.1f} {drift:>8s} {ate:>7s}")
    return 0 if all(len(r["poses"]) == r["frames"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
