import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def data_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("FPPS_DATA_DIR") or ROOT.parent / "shared" / "data")


def require(path: pathlib.Path) -> pathlib.Path:
    """Skips without the shared data, or fails under FPPS_REQUIRE_DATA=1 (CI)."""
    if not path.exists():
        if os.environ.get("FPPS_REQUIRE_DATA") == "1":
            pytest.fail(f"test data missing: {path}")
        pytest.skip(f"test data missing: {path} (set FPPS_DATA_DIR)")
    return path


def kitti_scan(seq: str, frame: int) -> pathlib.Path:
    return require(data_dir() / "kitti" / "sequences" / seq / "velodyne" / f"{frame:06d}.bin")


@pytest.fixture(scope="session")
def cli():
    """The C++ tool (FPPS_CLI, else build/fpps), for results to compare with."""
    path = pathlib.Path(os.environ.get("FPPS_CLI") or ROOT / "build" / "fpps")
    if not path.exists():
        if os.environ.get("FPPS_REQUIRE_DATA") == "1":
            pytest.fail(f"fpps tool missing: {path} (build it or set FPPS_CLI)")
        pytest.skip(f"fpps tool missing: {path}")

    def run(*args):
        out = subprocess.run([str(path), *map(str, args)], check=True, capture_output=True, text=True).stdout
        return json.loads(out)

    return run


def street(n=3000, seed=0):
    """A synthetic street-like cloud: a ground plane, two walls and poles."""
    rng = np.random.default_rng(seed)
    ground = np.c_[rng.uniform(-20, 20, n), rng.uniform(-8, 8, n), rng.normal(0, 0.01, n)]
    wall = np.c_[rng.uniform(-20, 20, n), np.full(n, 8.0), rng.uniform(0, 4, n)]
    wall2 = np.c_[np.full(n, 20.0), rng.uniform(-8, 8, n), rng.uniform(0, 4, n)]
    poles = np.c_[np.repeat(np.arange(-15, 16, 5.0), n // 7), rng.normal(-5, 0.1, 7 * (n // 7)),
                  rng.uniform(0, 3, 7 * (n // 7))]
    return np.vstack([ground, wall, wall2, poles]).astype(np.float32)


def motion(yaw=0.02, t=(0.3, -0.1, 0.02)):
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = t
    return T


def moved(points, T):
    return (points[:, :3].astype(np.float64) @ T[:3, :3].T + T[:3, 3]).astype(np.float32)
