"""Point-to-plane's target normals: a radius (fpps's default) or the k nearest points (small_gicp's),
measured. Two Markdown tables, rotation / translation error (mean / max) of fpps point-to-plane with
each kind beside small_gicp's PLANE_ICP (its 20-neighbour normals):

- small_gicp's registration test (its data/: source.ply, target.ply, T_target_source.txt, from a
  fetched koide3/small_gicp), 0.3 m voxels, its kinds of start: 4 noisy guesses (0.5 m, 10 deg),
  forward, inverse, and from 2 shifted sources;
- KITTI seq 07 (4 pairs) and the raw drive's 20 frames (19 pairs), both clouds whole at 0.25 m voxels.

    python bench/peers/normals_kinds.py SMALL_GICP_DATA_DIR   (fpps and small_gicp importable;
                                                               FPPS_DATA_DIR: default ../shared/data)
"""
import os
import sys

import numpy as np
import small_gicp

import fpps

KINDS = {"radius 0.5 m (default)": dict(normal_radius=0.5), "radius 1.0 m": dict(normal_radius=1.0),
         "10 neighbours": dict(normal_neighbors=10), "20 neighbours": dict(normal_neighbors=20)}
PEER = "small_gicp PLANE_ICP, 20 neighbours"


def error(T, truth):
    E = np.linalg.inv(truth) @ T
    return np.degrees(np.arccos(np.clip((np.trace(E[:3, :3]) - 1) / 2, -1, 1))), np.linalg.norm(E[:3, 3])


def pose(rng, shift, degrees, offset=0.0):
    axis = rng.uniform(-1, 1, 3)
    axis /= np.linalg.norm(axis)
    angle = np.radians(rng.uniform(-1, 1) * degrees + offset)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    T[:3, 3] = rng.uniform(-1, 1, 3) * shift
    return T


def voxels(points, size):
    return small_gicp.voxelgrid_sampling(np.asarray(points, np.float64), size)


def run(cases, row_name, out):
    """cases: (source cloud, target cloud, truth, init); every kind and the peer on each."""
    errors = {k: [] for k in list(KINDS) + [PEER]}
    for source, target, truth, init in cases:
        s, t = source.points()[:, :3].astype(np.float32), target.points()[:, :3].astype(np.float32)
        for kind, options in KINDS.items():
            r = fpps.align(s, t, method="point-to-plane", init=init, **options)
            errors[kind].append(error(r.transformation, truth))
        tree = small_gicp.KdTree(target)
        small_gicp.estimate_normals(target, tree, num_neighbors=20)
        r = small_gicp.align(target, source, tree, init, registration_type="PLANE_ICP",
                             max_correspondence_distance=1.0, num_threads=2)
        errors[PEER].append(error(r.T_target_source, truth))
    for kind, e in errors.items():
        a = np.array(e)
        out.append(f"| {row_name} | {kind} | {a[:, 0].mean():.3f} / {a[:, 0].max():.3f} | "
                   f"{100 * a[:, 1].mean():.2f} / {100 * a[:, 1].max():.2f} |")


def small_gicp_cases(data):
    truth = np.loadtxt(os.path.join(data, "T_target_source.txt"))
    source = voxels(fpps.read_cloud(os.path.join(data, "source.ply")), 0.3)
    target = voxels(fpps.read_cloud(os.path.join(data, "target.ply")), 0.3)
    rng = np.random.default_rng(1)
    noise = [np.eye(4)] + [pose(rng, 0.5, 10) for _ in range(3)]
    shifts = [pose(rng, 2.0, 90, 90) for _ in range(2)]
    cases = []
    for N in noise:
        cases.append((source, target, truth, N))
        cases.append((target, source, np.linalg.inv(truth), N))
        for S in shifts:
            moved = source.points()[:, :3] @ np.linalg.inv(S)[:3, :3].T + np.linalg.inv(S)[:3, 3]
            cases.append((small_gicp.PointCloud(moved), target, truth @ S, S @ N))
    return cases


def kitti_cases(root, pairs):
    seq = fpps.read_sequence(root)
    gt, Tr = seq.ground_truth, seq.velo_to_cam
    for i in range(min(pairs, len(seq.scans) - 1)):
        truth = np.linalg.inv(Tr) @ np.linalg.inv(gt[i]) @ gt[i + 1] @ Tr
        yield (voxels(fpps.read_cloud(seq.scans[i + 1]), 0.25), voxels(fpps.read_cloud(seq.scans[i]), 0.25), truth,
               np.eye(4))


def main():
    data = os.environ.get("FPPS_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))
    header = ["| data | normals | rotation error mean / max (deg) | translation error mean / max (cm) |",
              "|---|---|---|---|"]
    rows = list(header)
    run(small_gicp_cases(sys.argv[1]), "small_gicp's test, 16 starts", rows)
    print("\n".join(rows) + "\n")
    rows = list(header)
    run(kitti_cases(os.path.join(data, "kitti", "sequences", "07"), 4), "KITTI seq 07, 4 pairs", rows)
    run(kitti_cases(os.path.join(data, "kitti_raw_0005", "sequences", "00"), 19), "raw drive, 19 pairs", rows)
    print("\n".join(rows))


if __name__ == "__main__":
    main()
