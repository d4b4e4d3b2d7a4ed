"""Localization in a prior map: a map from a sequence's even frames at their ground-truth poses,
then its odd frames localized in it, one scan at a time.

    python localize_kitti.py SEQUENCE_DIR [--frames N] [--map MAP]

MAP is what `fpps map` wrote (a .pcd/.ply/.bin file, or a tile directory with --tile-size); without
it the map is built here from the even frames. Prints each frame's error against the ground truth.
"""
import argparse

import numpy as np

import fpps


def velodyne_poses(seq):
    """The ground truth as map <- Velodyne poses, the map's frame frame 0's Velodyne."""
    tr = seq.velo_to_cam
    first = np.linalg.inv(seq.ground_truth[0])
    return [np.linalg.inv(tr) @ first @ p @ tr for p in seq.ground_truth]


def build_map(seq, truth, frames, voxel=0.2):
    """The even frames placed by their poses, one point per voxel."""
    clouds = []
    for i in range(0, frames, 2):
        pts = fpps.read_cloud(seq.scans[i]).astype(np.float64)
        clouds.append(pts @ truth[i][:3, :3].T + truth[i][:3, 3])
    merged = np.vstack(clouds)
    _, keep = np.unique(np.floor(merged / voxel).astype(np.int64), axis=0, return_index=True)
    return merged[np.sort(keep)].astype(np.float32)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sequence")
    p.add_argument("--frames", type=int, default=0, help="the first N frames (0: all)")
    p.add_argument("--map", default=None, help="what fpps map wrote (default: built here from the even frames)")
    p.add_argument("--backend", default=None)
    a = p.parse_args()

    seq = fpps.read_sequence(a.sequence)
    if seq.ground_truth is None:
        raise SystemExit(f"fpps: {a.sequence} has no ground truth to place the map's scans and check the poses")
    frames = min(a.frames or len(seq.scans), len(seq.scans))
    truth = velodyne_poses(seq)
    prior_map = a.map if a.map else build_map(seq, truth, frames)
    off = np.eye(4)
    off[:3, 3] = [0.7, 0.7, 0.0]  # the first pose a guess, 1 m off
    localizer = fpps.Localizer(prior_map, truth[1] @ off, a.backend)
    errors = []
    for i in range(1, frames, 2):
        r = localizer.localize(fpps.read_cloud(seq.scans[i]))
        if r["lost"]:
            print(f"frame {i:4d}  lost ({100 * r['inlier_share']:.1f} % of its points near the map)")
            continue
        errors.append(np.linalg.norm(r["pose"][:3, 3] - truth[i][:3, 3]))
        print(f"frame {i:4d}  error {100 * errors[-1]:5.1f} cm  {r['latency_ms']:6.1f} ms"
              + ("  (found by the search)" if r["recovered"] else ""))
    print(f"{len(errors)} frames localized against {localizer.map_points} map points, "
          f"median error {100 * np.median(errors):.1f} cm")


if __name__ == "__main__":
    main()
