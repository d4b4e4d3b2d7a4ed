"""Every Python example runs (so none rots): on built-in data, the shared KITTI
frames, and the Ray example on a local Ray instance over two small sequences."""
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import fpps
from conftest import data_dir, require

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"


def run(*args, timeout=600):
    r = subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_align_numpy_on_synthetic_and_real_pairs():
    assert "converged=True" in run(EXAMPLES / "python" / "align_numpy.py")
    seq = data_dir() / "kitti" / "sequences" / "07" / "velodyne"
    out = run(EXAMPLES / "python" / "align_numpy.py", require(seq / "000001.bin"), seq / "000000.bin")
    assert out.count("converged=True") == 2


def test_odometry_kitti_reports_accuracy():
    seq = require(data_dir() / "kitti_raw_0005" / "sequences" / "00")
    out = run(EXAMPLES / "python" / "odometry_kitti.py", seq, "--frames", 8)
    assert out.count("frame ") == 8 and "ATE" in out and "drift n/a" in out


def test_ray_odometry_over_two_sequences():
    try:
        import ray  # noqa: F401
    except ImportError:
        if os.environ.get("FPPS_REQUIRE_DATA") == "1":  # CI installs the examples extra
            pytest.fail("ray missing: pip install .[examples]")
        pytest.skip("ray missing: pip install .[examples]")
    a = require(data_dir() / "kitti_raw_0005" / "sequences" / "00")
    b = require(data_dir() / "kitti" / "sequences" / "07")
    out = run(EXAMPLES / "ray_odometry.py", a, b, "--frames", 5)
    rows = [l for l in out.splitlines() if l.rstrip().endswith(tuple("0123456789"))]
    assert len(rows) == 2, out
    for row, path in zip(rows, (a, b)):
        # Standing still (identity poses) scores 0.14-0.23 m over these 5 frames: the bound is relative to it.
        gt = fpps.read_sequence(str(path)).ground_truth[:5]
        standing_still = fpps.evaluate(np.repeat(np.eye(4)[None], 5, axis=0), gt)["ate_m"]
        assert float(row.split()[-1]) < 0.1 * standing_still, (row, standing_still)


def test_localize_kitti_on_the_raw_frames():
    seq = require(data_dir() / "kitti_raw_0005" / "sequences" / "00")
    out = run(EXAMPLES / "python" / "localize_kitti.py", seq)
    assert "lost" not in out and out.count("frame ") == 10, out
    median_cm = float(out.split("median error ")[1].split()[0])
    assert median_cm < 15, out  # the OXTS poses' own noise is a few cm
