"""Generalized-ICP beside small_gicp's GICP (issue #33 section 4), one run, the same clouds for both:
whole KITTI scans (frame i+1 onto frame i) voxel-downsampled to 0.25 m (small_gicp's voxelgrid_sampling,
once, outside the timers), both clouds' covariances from 20 neighbours inside the time, 1.0 m, at most
50 iterations, 2 threads. One Markdown table, a row per sequence and engine: median latency per pair (median over
repeats), the ratio to small_gicp's, and the error against KITTI's ground truth (mean / max).

    python bench/peers/gicp_kitti.py [PAIRS] [REPEATS]   (fpps and small_gicp importable;
                                                          FPPS_DATA_DIR: default ../shared/data)
"""
import os
import statistics
import sys
import time

import numpy as np
import small_gicp

import fpps


def error(T, truth):
    E = np.linalg.inv(truth) @ T
    return np.degrees(np.arccos(np.clip((np.trace(E[:3, :3]) - 1) / 2, -1, 1))), np.linalg.norm(E[:3, 3])


def pairs(root, count):
    seq = fpps.read_sequence(root)
    gt, Tr = seq.ground_truth, seq.velo_to_cam
    for i in range(min(count, len(seq.scans) - 1)):
        truth = np.linalg.inv(Tr) @ np.linalg.inv(gt[i]) @ gt[i + 1] @ Tr
        thin = lambda scan: small_gicp.voxelgrid_sampling(np.asarray(fpps.read_cloud(scan), np.float64), 0.25)
        yield thin(seq.scans[i + 1]).points()[:, :3], thin(seq.scans[i]).points()[:, :3], truth


def small_gicp_gicp(source, target):
    s, t = small_gicp.PointCloud(source), small_gicp.PointCloud(target)
    t_tree, s_tree = small_gicp.KdTree(t, num_threads=2), small_gicp.KdTree(s, num_threads=2)
    small_gicp.estimate_covariances(t, t_tree, num_neighbors=20, num_threads=2)
    small_gicp.estimate_covariances(s, s_tree, num_neighbors=20, num_threads=2)
    r = small_gicp.align(t, s, t_tree, registration_type="GICP", max_correspondence_distance=1.0, num_threads=2,
                         max_iterations=50)
    return r.T_target_source, r.iterations


def engines():
    yield "small_gicp GICP (2 threads)", small_gicp_gicp
    for backend in ("cpu", "opencl"):
        if backend in fpps.backends():
            def run(source, target, backend=backend):
                r = fpps.align(source.astype(np.float32), target.astype(np.float32), method="gicp",
                               backend=backend, threads=2)
                return r.transformation, r.iterations
            yield f"fpps gicp, {backend} (2 threads)", run


def main():
    data = os.environ.get("FPPS_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    print("| data | engine | median ms | small_gicp / engine | iterations | rotation error mean / max (deg) "
          "| translation error mean / max (cm) |")
    print("|---|---|---|---|---|---|---|")
    for seq in ("07", "00"):
        cases = list(pairs(os.path.join(data, "kitti", "sequences", seq), count))
        points = statistics.mean(len(s) + len(t) for s, t, _ in cases) / 2
        label = f"seq {seq}, {len(cases)} pairs, {points:.0f} points a cloud"
        peer_ms = None
        for name, align in engines():
            ms, errors, iterations = [], [], []
            for source, target, truth in cases:
                runs = []
                for _ in range(repeats):
                    start = time.perf_counter()
                    T, its = align(source, target)
                    runs.append(1e3 * (time.perf_counter() - start))
                ms.append(statistics.median(runs))
                errors.append(error(T, truth))
                iterations.append(its)
            median, e = statistics.median(ms), np.array(errors)
            peer_ms = peer_ms or median
            print(f"| {label} | {name} | {median:.1f} | {peer_ms / median:.2f}x | {statistics.mean(iterations):.1f} "
                  f"| {e[:, 0].mean():.3f} / {e[:, 0].max():.3f} | {100 * e[:, 1].mean():.2f} / {100 * e[:, 1].max():.2f} |")

if __name__ == "__main__":
    main()
