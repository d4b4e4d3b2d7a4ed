"""fpps.Odometry, sequences and evaluation, and the GIL released while ICP runs."""
import threading
import time

import numpy as np
import pytest

import fpps
from conftest import data_dir, require, street, moved, motion


def test_odometry_follows_a_synthetic_drive():
    world = street(4000, seed=10)
    odo = fpps.Odometry("cpu", method="point-to-point")
    truth = [np.eye(4)]
    for k in range(6):
        truth.append(truth[-1] @ motion(0.005, (0.4, 0.0, 0.0)))
    for T in truth:
        odo.register(moved(world, np.linalg.inv(T)))  # the scan seen from pose T
    poses = odo.poses
    assert poses.shape == (7, 4, 4) and len(odo.latencies_ms) == 6
    assert np.abs(poses[-1][:3, 3] - truth[-1][:3, 3]).max() < 0.02


def test_odometry_on_the_shared_kitti_raw_frames_equals_the_cli(cli, tmp_path):
    seq_dir = require(data_dir() / "kitti_raw_0005" / "sequences" / "00")
    seq = fpps.read_sequence(str(seq_dir))
    assert len(seq.scans) == 20 and seq.ground_truth is not None
    odo = fpps.Odometry("cpu")  # the CLI's defaults
    for path in seq.scans[:6]:
        odo.register(fpps.read_cloud(path))
    out = tmp_path / "poses.txt"
    import subprocess, os, pathlib
    tool = os.environ.get("FPPS_CLI") or str(pathlib.Path(__file__).resolve().parents[2] / "build" / "fpps")
    subprocess.run([tool, "odometry", str(seq_dir), "--frames", "0:5", "--backend", "cpu", "--poses", str(out)],
                   check=True, capture_output=True)
    cli_poses = np.loadtxt(out).reshape(-1, 3, 4)
    np.testing.assert_allclose(odo.poses[:, :3, :], cli_poses, atol=1e-8)  # KITTI files carry 9 digits
    m = fpps.evaluate(odo.poses, seq.ground_truth[:6])
    assert m["segments"] == 0 and m["translation_percent"] is None  # 2.5 m: shorter than 10 m
    assert m["ate_m"] < 0.2


def test_odometry_on_a_livox_avia_equals_the_cli(cli, tmp_path):
    """A handheld narrow-field run, where the coarse-to-fine routes and the alternation stop act."""
    seq_dir = require(data_dir() / "livox_avia" / "sequences" / "00")
    seq = fpps.read_sequence(str(seq_dir))
    odo = fpps.Odometry("cpu")
    for path, stamp in zip(seq.scans[:16], seq.times[:16]):
        odo.register(fpps.read_cloud(path), stamp=stamp)
    out = tmp_path / "poses.txt"
    import subprocess, os, pathlib
    tool = os.environ.get("FPPS_CLI") or str(pathlib.Path(__file__).resolve().parents[2] / "build" / "fpps")
    subprocess.run([tool, "odometry", str(seq_dir), "--frames", "0:15", "--backend", "cpu", "--poses", str(out)],
                   check=True, capture_output=True)
    np.testing.assert_allclose(odo.poses[:, :3, :], np.loadtxt(out).reshape(-1, 3, 4), atol=1e-8)
    assert fpps._fpps.Settings.odometry().stop_alternating and not fpps._fpps.Settings().stop_alternating


def test_odometry_errors():
    with pytest.raises(ValueError, match="map"):
        fpps.Odometry(map="global")
    odo = fpps.Odometry()
    odo.register(street(seed=11))
    # 500 m away, no correspondence: posed by the prediction (the identity motion), flagged, and the run goes on.
    np.testing.assert_array_equal(odo.register(street(seed=11) + np.float32(500)), np.eye(4))
    assert odo.unregistered == [1]
    odo.register(street(seed=11))
    assert odo.unregistered == [1] and len(odo.poses) == 3
    with pytest.raises(ValueError):
        odo.register(np.zeros((5, 5), np.float32))


def main_thread_gaps_during(call):
    """Runs `call` in a thread while this thread counts Python loop iterations.

    Returns the call's duration, the iterations counted while it ran and the
    longest pause between two of them: a call that holds the GIL pauses this
    loop for as long as it runs; one that releases it lets the loop run on."""
    span = {}

    def work():
        span["start"] = time.perf_counter()
        call()
        span["end"] = time.perf_counter()

    thread = threading.Thread(target=work)
    stamps = []
    thread.start()
    while thread.is_alive():
        stamps.append(time.perf_counter())
    thread.join()
    inside = [s for s in stamps if span["start"] <= s <= span["end"]]
    edges = [span["start"]] + inside + [span["end"]]
    return span["end"] - span["start"], len(inside), max(b - a for a, b in zip(edges, edges[1:]))


@pytest.mark.parametrize("verb", ["align", "register"])
def test_the_gil_is_released_while_icp_runs(verb):
    target = street(30000, seed=12)
    source = moved(target[::3], np.linalg.inv(motion(0.03, (0.5, 0.2, 0))))
    if verb == "align":
        call = lambda: fpps.align(source, target, backend="flann", threads=1)
    else:
        odo = fpps.Odometry(backend="flann", threads=1, map="frame", sample=0)
        odo.register(target)
        call = lambda: odo.register(source)
    duration, iterations, longest_pause = main_thread_gaps_during(call)
    print(f"{verb}: {duration * 1e3:.0f} ms, {iterations} loop iterations beside it, "
          f"longest pause {longest_pause * 1e3:.1f} ms")
    assert duration > 0.05, "too short a call to tell"
    assert iterations > 2000
    assert longest_pause < 0.25 * duration


def test_read_sequence_sets_aside_ground_truth_without_tr(tmp_path):
    seq = tmp_path / "sequences" / "00"
    (seq / "velodyne").mkdir(parents=True)
    (tmp_path / "poses").mkdir()
    for i in range(3):
        np.c_[street(500, seed=i), np.zeros(len(street(500, seed=i)), np.float32)].tofile(seq / "velodyne" / f"{i:06d}.bin")
    (seq / "calib.txt").write_text("P0: 1 0 0 0 0 1 0 0 0 0 1 0\n")
    (tmp_path / "poses" / "00.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n" * 3)
    s = fpps.read_sequence(str(seq))
    assert s.ground_truth is None and "no Tr line" in s.ground_truth_warning
    v = fpps.read_sequence(str(seq), velodyne_poses=True)
    assert v.ground_truth.shape == (3, 4, 4) and v.ground_truth_warning == ""


def test_a_motion_prior_keeps_a_swung_sensor_on_its_path(tmp_path):
    """A handheld-like swing (+-20 degrees a frame, in turn) defeats constant velocity; the true motion,
    2 degrees and 5 cm off, as the prior keeps the odometry on the path."""
    import subprocess
    from fpps.cli import engine
    subprocess.run([engine(), "synth", "--out", str(tmp_path), "--frames", "8", "--seed", "4",
                    "--heading-swing", "10"], check=True, capture_output=True)
    seq = fpps.read_sequence(str(tmp_path / "sequences" / "00"))
    Tr = seq.velo_to_cam
    truth = [np.linalg.inv(Tr) @ P @ Tr for P in seq.ground_truth]
    truth = [np.linalg.inv(truth[0]) @ V for V in truth]
    rng = np.random.default_rng(3)

    def off(M):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        a = np.radians(2.0)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        D = np.eye(4)
        D[:3, :3] = np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K
        D[:3, 3] = 0.05 * axis
        return M @ D

    def run(with_prior):
        odo = fpps.Odometry("cpu")
        try:
            for k, path in enumerate(seq.scans):
                prior = off(np.linalg.inv(truth[k - 1]) @ truth[k]) if with_prior and k else None
                odo.register(fpps.read_cloud(path), prior=prior)
        except RuntimeError:  # lost track
            return np.inf
        return max(np.linalg.norm(P[:3, 3] - T[:3, 3]) for P, T in zip(odo.poses, truth))

    assert run(False) > 1.0
    assert run(True) < 0.1
    with pytest.raises(ValueError):
        fpps.Odometry("cpu").register(fpps.read_cloud(seq.scans[0]), prior=np.eye(3))


@pytest.mark.parametrize("kwargs,match", [
    (dict(voxel_size=0), "voxel"),
    (dict(voxel_size=-1), "voxel"),
    (dict(points_per_voxel=0), "points per voxel|points_per_voxel"),
    (dict(map_radius=0), "radius"),
    (dict(map_voxel=-0.1), "voxel"),
    (dict(source_voxel=-1), "source_voxel"),
    (dict(sample=-1), "sample"),
])
def test_bad_odometry_map_options_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        odometry = fpps.Odometry(**kwargs)
        odometry.register(street())


def test_localizer_lands_scans_on_a_prior_map_and_reports_a_lost_one():
    world = street(20000, seed=30)
    truth = [motion(0.01 * k, (0.5 * k, 0.1 * k, 0)) for k in range(4)]  # map <- sensor
    scans = [moved(street(6000, seed=40 + k), np.linalg.inv(T)) for k, T in enumerate(truth)]
    loc = fpps.Localizer(world, truth[0] @ motion(0.03, (0.4, -0.3, 0)), sample=0)
    assert loc.map_points == len(world)
    for T, scan in zip(truth, scans):
        r = loc.localize(scan)
        assert not r["lost"] and r["inlier_share"] > 0.95, r
        assert np.abs(r["pose"][:3, 3] - T[:3, 3]).max() < 0.01, (r["pose"], T)
        sd = np.sqrt(np.diag(r["covariance"]))  # the estimate's, in the map's frame
        assert (sd > 0).all() and sd[3:].max() < 0.01, sd
    elsewhere = moved(scans[0], motion(0, (300, 0, 0)))  # beyond the search around the last pose
    r = loc.localize(elsewhere)
    assert r["lost"] and not r["recovered"] and r["covariance"] is None, r
    assert not loc.localize(scans[3])["lost"]
    with pytest.raises(ValueError, match="map"):
        fpps.Localizer(np.zeros((0, 3), np.float32), np.eye(4))


def write_tiles(folder, points, size):
    """A tile directory as `fpps map --tile-size` writes it: tiles.txt and one KITTI .bin a tile."""
    keys = np.floor(points[:, :2] / size).astype(int)
    folder.mkdir()
    lines = ["fpps map tiles", f"tile_size {size}"]
    for ix, iy in sorted(set(map(tuple, keys))):
        tile = points[(keys[:, 0] == ix) & (keys[:, 1] == iy)]
        np.c_[tile, np.zeros(len(tile))].astype(np.float32).tofile(folder / f"{ix}_{iy}.bin")
        lines.append(f"{ix} {iy} {len(tile)}")
    (folder / "tiles.txt").write_text("\n".join(lines) + "\n")


def test_localizer_reads_a_tile_directory_and_a_map_file_by_path(tmp_path):
    world = np.vstack([street(20000, seed=30), street(20000, seed=31) + np.float32([60, 0, 0])])  # two blocks
    truth = [motion(0.01 * k, (0.5 * k, 0.1 * k, 0)) for k in range(4)]
    scans = [moved(street(6000, seed=40 + k), np.linalg.inv(T)) for k, T in enumerate(truth)]  # the first block
    write_tiles(tmp_path / "tiles", world, 10.0)
    np.c_[world, np.zeros(len(world))].astype(np.float32).tofile(tmp_path / "map.bin")
    start = truth[0] @ motion(0.03, (0.4, -0.3, 0))
    whole = fpps.Localizer(tmp_path / "map.bin", start, sample=0)
    tiled = fpps.Localizer(tmp_path / "tiles", start, sample=0, tile_range=25.0)
    assert whole.map_points == len(world) and tiled.tile_loads == 0
    for T, scan in zip(truth, scans):
        a, b = whole.localize(scan), tiled.localize(scan)
        assert not a["lost"] and not b["lost"], (a, b)
        for r in (a, b):
            assert np.abs(r["pose"][:3, 3] - T[:3, 3]).max() < 0.01, (r["pose"], T)
        assert 0 < b["map_points"] < len(world)  # the tiles within 25 m: the first block's
    assert tiled.tile_loads > 0 and tiled.map_points < len(world)


def test_the_gil_is_released_while_the_localizer_runs():
    world = street(200000, seed=50)
    scan = moved(street(30000, seed=51), np.linalg.inv(motion(0.02, (0.3, 0.1, 0))))
    loc = fpps.Localizer(world, np.eye(4), backend="flann", threads=1, sample=0)
    duration, iterations, longest_pause = main_thread_gaps_during(lambda: loc.localize(scan))  # the map's tree too
    print(f"localize: {duration * 1e3:.0f} ms, {iterations} loop iterations beside it, "
          f"longest pause {longest_pause * 1e3:.1f} ms")
    assert duration > 0.05, "too short a call to tell"
    assert iterations > 2000
    assert longest_pause < 0.25 * duration


def test_an_array_changed_after_it_was_handed_over_changes_nothing():
    """set_target and Localizer copy the points: the caller's array is theirs to change."""
    target = street(seed=52)
    source = moved(target[::3], np.linalg.inv(motion(0.02, (0.3, 0, 0))))
    icp = fpps.IterativeClosestPoint("cpu")
    icp.set_target(target)
    before = icp.align(source).transformation
    target += np.float32(50)
    np.testing.assert_array_equal(icp.align(source).transformation, before)
    world = street(20000, seed=53)
    scan = moved(world[::4], np.linalg.inv(motion(0.01, (0.2, 0.1, 0))))
    fresh = fpps.Localizer(world.copy(), np.eye(4), sample=0).localize(scan)
    loc = fpps.Localizer(world, np.eye(4), sample=0)
    world[:] = 0
    got = loc.localize(scan)
    assert not got["lost"]
    np.testing.assert_array_equal(got["pose"], fresh["pose"])
