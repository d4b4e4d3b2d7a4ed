"""Align two clouds held as NumPy arrays, as they come from other libraries.

    python align_numpy.py [SOURCE TARGET]      (files: KITTI .bin, PCD, PLY)

Without files it builds a synthetic pair. Open3D's `np.asarray(pcd.points)` is an
(N, 3) float64 array: fpps takes it as it is (float32 C-contiguous arrays are read
without a copy).
"""
import sys

import numpy as np

import fpps


def synthetic_pair():
    rng = np.random.default_rng(0)
    ground = np.c_[rng.uniform(-20, 20, 5000), rng.uniform(-20, 20, 5000), rng.normal(0, 0.02, 5000)]
    walls = np.c_[rng.uniform(-20, 20, 5000), np.full(5000, 10.0), rng.uniform(0, 5, 5000)]
    box = np.c_[np.full(3000, 8.0), rng.uniform(-3, 3, 3000), rng.uniform(0, 2, 3000)]
    target = np.vstack([ground, walls, box])  # float64, as Open3D hands it over
    yaw = np.radians(2.0)
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    source = (target - [0.4, 0.1, 0.0]) @ R  # the same scene seen after a small motion
    return source, target


def main():
    if len(sys.argv) == 3:
        source, target = fpps.read_cloud(sys.argv[1]), fpps.read_cloud(sys.argv[2])
        source = fpps.random_sample(source, 4096, seed=1)  # the paper's protocol
    else:
        source, target = synthetic_pair()
    result = fpps.align(source, target)  # 1.0 m, 50 iterations, epsilon 1e-5; backend cpu
    print(result)
    print(np.array2string(result.transformation, precision=5, suppress_small=True))
    plane = fpps.align(source, target, method="point-to-plane")
    print("point-to-plane:", plane)
    return 0 if result.converged and plane.converged else 1


if __name__ == "__main__":
    sys.exit(main())
