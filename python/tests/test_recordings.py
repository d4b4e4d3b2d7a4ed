"""Recordings through the pip-installed `fpps` command and fpps.read_recording: ROS 1 bags, ROS 2
bags (sqlite3 and MCAP) and bare MCAP written with rosbags' writers from the shared KITTI frames."""
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import fpps
import fpps.cli
from conftest import data_dir, require
from recordings import VELODYNE, with_missing_returns, write

FRAMES = 6
KINDS = ["ros1", "sqlite3", "mcap"]


def command() -> str:
    """The installed package's fpps command (beside this interpreter, as pip puts it)."""
    path = pathlib.Path(sys.executable).parent / "fpps"
    assert path.exists(), f"pip install put no fpps command at {path}"
    return str(path)


def run(*args, check=True):
    r = subprocess.run([command(), *map(str, args)], capture_output=True, text=True, timeout=600)
    if check and r.returncode != 0:
        raise AssertionError(f"fpps {' '.join(map(str, args))}: rc {r.returncode}\n{r.stderr}")
    return r


@pytest.fixture(scope="module")
def raw_frames():
    folder = require(data_dir() / "kitti_raw_0005" / "sequences" / "00" / "velodyne")
    return [np.fromfile(folder / f"{i:06d}.bin", np.float32).reshape(-1, 4) for i in range(FRAMES)]


@pytest.fixture(scope="module")
def bin_folder(raw_frames, tmp_path_factory):
    """The same frames as a plain folder of .bin scans (no calibration, no ground truth)."""
    folder = tmp_path_factory.mktemp("bins")
    src = data_dir() / "kitti_raw_0005" / "sequences" / "00" / "velodyne"
    for i in range(FRAMES):
        os.symlink(src / f"{i:06d}.bin", folder / f"{i:06d}.bin")
    return folder


@pytest.fixture(scope="module")
def recordings(raw_frames, tmp_path_factory):
    """One recording of each kind, with NaN and (0, 0, 0) returns between the points; MCAP organized."""
    root = tmp_path_factory.mktemp("recordings")
    frames = [with_missing_returns(f) for f in raw_frames]
    out = {}
    for kind in KINDS:
        name = root / (kind + ".bag" if kind == "ros1" else kind)
        out[kind] = write(name, kind, frames, organized=64 if kind == "mcap" else 0, extra_topics=["/chatter"])
    out["bare-mcap"] = next(out["mcap"].glob("*.mcap"))
    return out


def test_read_recording_gives_the_points_without_missing_returns(recordings, raw_frames):
    for kind, path in recordings.items():
        got = list(fpps.read_recording(path))
        assert len(got) == FRAMES, kind
        for k, (stamp, points) in enumerate(got):
            assert stamp == 1_300_000_000_000_000_000 + 100_000_000 * k, kind
            assert points.dtype == np.float32 and points.shape == (len(raw_frames[k]), 3), kind
            assert np.array_equal(points, raw_frames[k][:, :3]), kind


def test_recording_carries_per_point_time_intensity_and_ring(recordings, raw_frames):
    with fpps.Recording(recordings["ros1"]) as rec:
        scan = next(iter(rec))
    assert scan.times is not None and scan.times.min() == 0.0 and 0.09 < scan.times.max() < 0.1
    assert np.array_equal(scan.intensity, raw_frames[0][:, 3])
    assert scan.ring is not None and scan.ring.dtype == np.int32


@pytest.mark.parametrize("kind", KINDS + ["bare-mcap"])
def test_odometry_on_a_recording_equals_the_bin_trajectory_bit_for_bit(kind, recordings, bin_folder, tmp_path):
    expected, got = tmp_path / "bin.txt", tmp_path / "rec.txt"
    run("odometry", bin_folder, "--poses", expected)
    r = run("odometry", recordings[kind], "--topic", "/velodyne_points", "--poses", got, "--tum", tmp_path / "t.txt")
    assert f"{FRAMES - 1} frames registered" in r.stdout
    assert got.read_bytes() == expected.read_bytes()
    assert len(expected.read_text().splitlines()) == FRAMES
    tum = [line.split() for line in (tmp_path / "t.txt").read_text().splitlines()]
    assert [float(t[0]) for t in tum] == pytest.approx([1.3e9 + 0.1 * k for k in range(FRAMES)], abs=1e-6)


def test_recording_times_drive_the_deskew(recordings, bin_folder, tmp_path):
    """Per-point times deskew (the recording's), azimuth without (the .bin's): close, not the same."""
    by_time, by_azimuth = tmp_path / "time.txt", tmp_path / "azimuth.txt"
    run("odometry", recordings["sqlite3"], "--deskew", "on", "--poses", by_time)
    run("odometry", bin_folder, "--deskew", "on", "--poses", by_azimuth)
    a = np.loadtxt(by_time).reshape(-1, 3, 4)
    b = np.loadtxt(by_azimuth).reshape(-1, 3, 4)
    assert not np.array_equal(a, b)
    assert np.abs(a[:, :, 3] - b[:, :, 3]).max() < 0.02


def timed_pcd(path):
    """x y z intensity and each point's capture time from a scan `fpps synth --moving-sweep` wrote."""
    data = path.read_bytes()
    start = data.index(b"DATA binary\n") + len(b"DATA binary\n")
    rec = np.frombuffer(data[start:], np.float32).reshape(-1, 5)
    return rec[:, :4].copy(), rec[:, 4].copy()


def test_a_moving_sweep_recorded_with_its_times_deskews_as_its_scans_do(tmp_path):
    """Deskew end to end through the pip command: a sweep that moves while it turns (a quarter turn from
    KITTI's start, so azimuth's seam is in the wrong place), its capture times in a ROS 2 MCAP recording,
    gives the poses the same scans give from their .pcd files, under half the error of no deskew and
    nearer than azimuth times (the recording without its time field); the true motion as the prior."""
    run("synth", "--out", tmp_path / "sweep", "--frames", 12, "--seed", 3, "--moving-sweep", "--sweep-start", 90,
        "--heading-swing", 1)
    seq = tmp_path / "sweep" / "sequences" / "00"
    frames, times = zip(*(timed_pcd(p) for p in sorted((seq / "velodyne").glob("*.pcd"))))
    assert all(0 <= t.min() and t.max() <= 0.1 for t in times) and np.ptp(times[1]) > 0.09
    no_time = [f for f in VELODYNE if f[0] != "time"]
    timed = write(tmp_path / "timed", "mcap", frames, times=times)
    azimuth = write(tmp_path / "azimuth", "mcap", frames, layout=no_time)
    # Velodyne-frame truth (synth's poses are camera-frame, P = Tr V Tr^-1): the prior and the score.
    words = (seq / "calib.txt").read_text().split()
    tr = np.vstack([np.array(words[1:13], float).reshape(3, 4), [0, 0, 0, 1]])
    cam = np.loadtxt(tmp_path / "sweep" / "poses" / "00.txt").reshape(-1, 3, 4)
    truth = [np.linalg.inv(tr) @ np.vstack([p, [0, 0, 0, 1]]) @ tr for p in cam]
    prior = tmp_path / "prior.txt"
    np.savetxt(prior, np.array([t[:3].reshape(-1) for t in truth]), fmt="%.12e")

    def poses(source, *flags):
        out = tmp_path / f"poses{len(list(tmp_path.glob('poses*')))}.txt"
        run("odometry", source, "--prior", prior, "--poses", out, *flags)
        return out

    def ate(path):
        got = np.loadtxt(path).reshape(-1, 3, 4)[:, :, 3]
        return float(np.sqrt(np.mean(np.sum((got - np.array([t[:3, 3] for t in truth])) ** 2, axis=1))))

    from_files = poses(seq, "--deskew", "on", "--velodyne-poses")
    from_recording = poses(timed, "--deskew", "on")
    # The same bits from frame 1 on; frame 0 is the folder's ground truth there (the identity to 1e-17).
    assert from_recording.read_text().splitlines()[1:] == from_files.read_text().splitlines()[1:]
    np.testing.assert_allclose(np.loadtxt(from_recording), np.loadtxt(from_files), rtol=0, atol=1e-15)
    by_time, off, by_azimuth = ate(from_recording), ate(poses(timed, "--deskew", "off")), ate(poses(azimuth, "--deskew", "on"))
    print(f"deskew ATE: capture times {by_time:.4f} m, off {off:.4f} m, azimuth {by_azimuth:.4f} m")
    assert by_time < 0.5 * off and by_time < by_azimuth


def test_the_command_has_the_tools_verbs():
    out = run("--help").stdout
    for verb in ("align", "odometry", "eval", "synth", "bench", "devices", "map", "localize"):
        assert verb in out
    for verb in ("odometry", "map", "localize"):
        assert "frame stream" in run(verb, "--help").stdout


def test_a_frame_range_of_a_recording(recordings, bin_folder, tmp_path):
    run("odometry", bin_folder, "--frames", "2:4", "--poses", tmp_path / "a.txt")
    run("odometry", recordings["ros1"], "--frames", "2:4", "--poses", tmp_path / "b.txt")
    assert (tmp_path / "a.txt").read_bytes() == (tmp_path / "b.txt").read_bytes()


@pytest.mark.parametrize("kind", ["ros1", "mcap"])
def test_map_and_localize_of_a_recording_equal_the_bin_folders(kind, recordings, bin_folder, tmp_path):
    """A map from the even frames at odometry's poses, the odd frames localized in it: the same bytes
    from the recording (with its NaN and (0, 0, 0) returns; MCAP organized) as from the .bin folder."""
    poses = tmp_path / "odometry.txt"
    run("odometry", bin_folder, "--poses", poses)
    (tmp_path / "init.txt").write_text(poses.read_text().splitlines()[1] + "\n")
    out = {}
    for name, source in (("bin", bin_folder), ("rec", recordings[kind])):
        m = run("map", source, "--poses", poses, "--every", "2", "--out", tmp_path / f"{name}.pcd")
        assert f"{FRAMES // 2} scans" in m.stdout, m.stdout
        loc = run("localize", source, "--map", tmp_path / "bin.pcd", "--init", tmp_path / "init.txt",
                  "--frames", f"1:{FRAMES - 1}", "--every", "2", "--poses", tmp_path / f"{name}_poses.txt")
        assert f"{FRAMES // 2} frames" in loc.stdout and " 0 lost" in loc.stdout, loc.stdout
        out[name] = [(tmp_path / f"{name}.pcd").read_bytes(), (tmp_path / f"{name}_poses.txt").read_bytes()]
    assert out["rec"] == out["bin"]
    landed = np.loadtxt(tmp_path / "rec_poses.txt").reshape(-1, 3, 4)
    odometry = np.loadtxt(poses).reshape(-1, 3, 4)[1::2]
    assert np.abs(landed[:, :, 3] - odometry[:, :, 3]).max() < 0.05  # the odd frames where odometry put them


def one_line_error(r, *words):
    assert r.returncode == 1, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fpps:"), r.stderr
    assert "Traceback" not in r.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_bad_recordings_give_one_line_errors(recordings, raw_frames, tmp_path):
    one_line_error(run("odometry", recordings["ros1"], "--topic", "/points", check=False),
                   "no topic /points", "/velodyne_points")
    one_line_error(run("odometry", recordings["mcap"], "--topic", "/chatter", check=False),
                   "String", "not sensor_msgs/PointCloud2", "/velodyne_points")
    one_line_error(run("odometry", tmp_path / "missing.bag", check=False), "no such recording")
    truncated = tmp_path / "truncated.bag"
    data = recordings["ros1"].read_bytes()
    truncated.write_bytes(data[:len(data) // 2])
    one_line_error(run("odometry", truncated, check=False), "truncated.bag")
    corrupt = tmp_path / "corrupt.bag"
    corrupt.write_bytes(data[:4000] + b"\xff" * 4000 + data[8000:])
    one_line_error(run("odometry", corrupt, check=False), "corrupt.bag")
    empty = write(tmp_path / "empty.bag", "ros1", [])
    one_line_error(run("odometry", empty, check=False), "needs at least two frames")
    two = write(tmp_path / "two.bag", "ros1", raw_frames[:2], topic=["/front", "/rear"])
    one_line_error(run("odometry", two, check=False), "several", "/front", "/rear", "--topic")
    one_line_error(run("odometry", two, "--topic", "/front", "--frames", "0:0", check=False), "at least two frames")

def test_the_cpp_tool_names_the_command_for_recordings(recordings):
    r = subprocess.run([fpps.cli.engine(), "odometry", str(recordings["ros1"])], capture_output=True, text=True)
    assert r.returncode == 1 and "pip install" in r.stderr and "Traceback" not in r.stderr
