"""LiDAR odometry over a KITTI sequence folder, one scan at a time.

    python odometry_kitti.py SEQUENCE_DIR [--frames N] [--map local]

Prints each pose and, with ground truth, KITTI's drift metric and the ATE.
"""
import argparse
import time

import numpy as np

import fpps


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sequence")
    p.add_argument("--frames", type=int, default=0, help="at most this many frames (0: all)")
    p.add_argument("--map", default="frame", choices=["frame", "local"])
    p.add_argument("--backend", default=None)
    a = p.parse_args()

    seq = fpps.read_sequence(a.sequence)
    scans = seq.scans[: a.frames] if a.frames else seq.scans
    odometry = fpps.Odometry(a.backend, map=a.map)  # point-to-plane, constant velocity
    start = time.perf_counter()
    for i, path in enumerate(scans):
        pose = odometry.register(fpps.read_cloud(path))
        print(f"frame {i:4d}  x {pose[0, 3]:8.3f}  y {pose[1, 3]:8.3f}  z {pose[2, 3]:7.3f}")
    seconds = time.perf_counter() - start
    print(f"{len(scans)} frames in {seconds:.2f} s, {np.mean(odometry.latencies_ms):.1f} ms of registration per frame")
    if seq.ground_truth is not None:
        gt = seq.ground_truth[: len(scans)]
        poses = fpps.to_camera_poses(odometry.poses, seq.velo_to_cam, gt[0])
        m = fpps.evaluate(poses, gt)
        drift = "n/a (path too short)" if m["segments"] == 0 else f"{m['translation_percent']:.2f} %"
        print(f"drift {drift}, ATE {m['ate_m']:.3f} m")


if __name__ == "__main__":
    main()
