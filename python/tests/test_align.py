"""fpps.align and fpps.IterativeClosestPoint: results, array handling, errors."""
import os

import numpy as np
import pytest

import fpps
from conftest import kitti_scan, moved, motion, street

BACKENDS = [b for b in fpps.backends() if b != "xrt"]  # xrt needs an Alveo card


@pytest.mark.parametrize("backend", BACKENDS)
def test_recovers_a_known_motion(backend):
    target = street()
    T = motion()
    source = moved(target, np.linalg.inv(T))
    r = fpps.align(source, target, backend=backend)
    assert r.converged
    assert r.transformation.dtype == np.float64 and r.transformation.shape == (4, 4)
    assert np.abs(r.transformation - T).max() < 2e-3
    assert r.iterations > 1 and r.rmse < 0.05 and r.time_ms > 0
    c = r.covariance  # of (rx, ry, rz, tx, ty, tz) at the solution
    assert c.shape == (6, 6) and np.array_equal(c, c.T)
    assert (np.diag(c) > 0).all() and np.sqrt(np.diag(c)[3:]).max() < 0.01
    assert np.linalg.norm(r.weakest_translation) == pytest.approx(1.0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("seq,frame", [("07", 0), ("00", 0)])
def test_equals_the_cli_bit_for_bit_on_kitti(cli, backend, seq, frame):
    """The same pair, the paper's protocol (4096 sampled points): the C++ tool's transform, exactly."""
    s, t = kitti_scan(seq, frame + 1), kitti_scan(seq, frame)
    j = cli("align", "--source", s, "--target", t, "--sample", 4096, "--seed", 1, "--backend", backend, "--json")
    source = fpps.random_sample(fpps.read_cloud(s), 4096, 1)  # the same points as --sample 4096 --seed 1
    r = fpps.align(source, fpps.read_cloud(t), backend=backend)
    assert r.iterations == j["iterations"]
    assert r.converged == j["converged"]
    np.testing.assert_array_equal(r.transformation.ravel(), np.asarray(j["transformation"], dtype=np.float64))
    assert r.fitness == j["fitness"] and r.rmse == j["rmse"]
    np.testing.assert_array_equal(r.covariance.ravel(), np.asarray(j["covariance"], dtype=np.float64))
    np.testing.assert_array_equal(r.weakest_translation, j["weakest_translation"])


def test_kept_target_gives_the_same_as_one_call():
    target = street(seed=1)
    icp = fpps.IterativeClosestPoint("cpu")
    icp.set_target(target)
    for k in range(3):
        T = motion(0.01 * k, (0.1 * k, 0, 0))
        src = moved(target[::3], np.linalg.inv(T))
        a = icp.align(src)
        b = fpps.align(src, target, backend="cpu")
        np.testing.assert_array_equal(a.transformation, b.transformation)
        assert a.iterations == b.iterations


def test_init_is_applied():
    target = street(seed=2)
    T = motion(0.05, (1.5, 0.5, 0))
    source = moved(target, np.linalg.inv(T))
    far = fpps.align(source, target, max_correspondence_distance=0.5)
    near = fpps.align(source, target, max_correspondence_distance=0.5, init=T)
    assert np.abs(near.transformation - T).max() < 1e-3
    assert np.abs(far.transformation - T).max() > 1e-2


@pytest.mark.parametrize("convert", [
    lambda a: a.astype(np.float64),
    lambda a: np.asfortranarray(a),
    lambda a: np.c_[a, np.ones(len(a), np.float32)],  # (N, 4): KITTI's x y z reflectance
    lambda a: np.c_[a, np.zeros(len(a))][:, :4].astype(np.float64, order="F"),
])
def test_layouts_and_dtypes_give_identical_results(convert):
    target = street(seed=3)
    source = moved(target[::2], np.linalg.inv(motion()))
    ref = fpps.align(source, target)
    r = fpps.align(convert(source), convert(target))
    np.testing.assert_array_equal(r.transformation, ref.transformation)


def test_float32_c_contiguous_input_is_not_copied():
    """The module reads such arrays as they are; any other array is converted by NumPy, once per cloud."""
    a = street(seed=4)
    b = moved(a, np.linalg.inv(motion()))
    assert a.flags.c_contiguous and a.dtype == np.float32 and b.dtype == np.float32
    before = fpps._fpps._numpy_conversions()
    fpps.align(b, a)
    assert fpps._fpps._numpy_conversions() == before
    fpps.align(b.astype(np.float64), np.asfortranarray(a))  # a float64 source, a column-major target
    assert fpps._fpps._numpy_conversions() == before + 2


def test_point_to_plane():
    target = street(seed=5)
    T = motion(0.01, (0.2, 0.1, 0))
    r = fpps.align(moved(target[::4], np.linalg.inv(T)), target, method="point-to-plane")
    assert r.converged and np.abs(r.transformation - T).max() < 2e-3
    k = fpps.align(moved(target[::4], np.linalg.inv(T)), target, method="point-to-plane", normal_neighbors=20)
    assert k.converged and np.abs(k.transformation - T).max() < 2e-3
    assert not np.array_equal(k.transformation, r.transformation)  # other normals, other bits


def test_gicp():
    target = street(seed=5)
    T = motion(0.01, (0.2, 0.1, 0))
    source = moved(target[::4], np.linalg.inv(T))
    r = fpps.align(source, target, method="gicp", transformation_epsilon=1e-10)
    assert r.converged and np.abs(r.transformation - T).max() < 2e-3
    assert r.covariance.shape == (6, 6) and np.all(np.isfinite(r.covariance))
    k = fpps.align(source, target, method="gicp", gicp_neighbors=10, transformation_epsilon=1e-10)
    assert k.converged and np.abs(k.transformation - T).max() < 2e-3
    assert not np.array_equal(k.transformation, r.transformation)  # other covariances, other bits
    for backend in fpps.backends():
        if backend != "xrt":
            b = fpps.align(source, target, method="gicp", transformation_epsilon=1e-10, backend=backend)
            assert np.array_equal(b.transformation, r.transformation), backend


def test_symmetric():
    target = street(seed=5)
    T = motion(0.05, (0.4, 0.1, 0))
    source = moved(target[::4], np.linalg.inv(T))
    r = fpps.align(source, target, method="symmetric")
    assert r.converged and np.abs(r.transformation - T).max() < 2e-3
    for backend in fpps.backends():
        if backend != "xrt":
            b = fpps.align(source, target, method="symmetric", backend=backend)
            assert np.array_equal(b.transformation, r.transformation), backend


@pytest.mark.parametrize("bad,match", [
    (np.zeros((10, 2), np.float32), "shape"),
    (np.zeros((10,), np.float32), "shape"),
    (np.zeros((10, 3), np.int32), "float32 or float64"),
    (np.zeros((0, 3), np.float32), "no finite points"),
    (np.full((10, 3), np.nan, np.float32), "no finite points"),
    ("not an array", "NumPy array|shape|float"),
])
def test_bad_clouds_raise_value_error(bad, match):
    with pytest.raises(ValueError, match=match):
        fpps.align(bad, street())
    with pytest.raises(ValueError, match=match):
        fpps.align(street(), bad)


def test_anderson_acceleration_needs_fewer_iterations_for_the_same_motion():
    """Seq 00's pair (26 plain iterations): accelerated, under 60 % as many, to within a centimetre."""
    source = fpps.random_sample(fpps.read_cloud(kitti_scan("00", 1)), 4096, 1)
    target = fpps.read_cloud(kitti_scan("00", 0))
    plain, fast = fpps.align(source, target), fpps.align(source, target, anderson=5)
    assert fast.converged and 5 * fast.iterations < 3 * plain.iterations
    assert np.abs(fast.transformation[:3, 3] - plain.transformation[:3, 3]).max() < 0.01
    assert fast.rmse < plain.rmse * 1.01


@pytest.mark.parametrize("kwargs,match", [
    (dict(max_correspondence_distance=-1), "max correspondence distance"),
    (dict(max_iterations=0), "iteration"),
    (dict(transformation_epsilon=-1), "epsilon"),
    (dict(method="point-to-line"), "method"),
    (dict(backend="nope"), "unknown or unavailable backend"),
    (dict(search="kd"), "search"),
    (dict(anderson=-1), "Anderson"),
    (dict(init=np.eye(3)), "4 x 4"),
    (dict(init=np.diag([2.0, 1, 1, 1])), "rigid"),
])
def test_bad_settings_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fpps.align(street(), street(), **kwargs)


def test_too_few_correspondences_is_reported_not_converged():
    a = street(seed=6)
    r = fpps.align(a + np.float32(100), a)
    assert not r.converged and r.stop_reason == "not_enough_correspondences"
    assert r.covariance is None and r.weakest_translation is None


@pytest.mark.skipif("opencl" not in fpps.backends(), reason="built without OpenCL")
def test_missing_opencl_device_raises_runtime_error():
    with pytest.raises(RuntimeError, match="no OpenCL device|device"):
        fpps.align(street(), street(), backend="opencl", device="no-such-device-xyz")


@pytest.mark.skipif("opencl" not in fpps.backends(), reason="built without OpenCL")
def test_failed_kernel_build_raises_runtime_error_with_the_log(tmp_path):
    (tmp_path / "nn_accumulate.cl").write_text("__kernel void nn_accumulate(__global float* x) { x[0] = oops_here; }\n")
    icp = fpps.IterativeClosestPoint("opencl", search="brute", kernel_dir=tmp_path)
    icp.set_target(street())
    with pytest.raises(RuntimeError, match="oops_here"):
        icp.align(street())


def test_read_cloud_and_errors(tmp_path):
    a = street(seed=7)
    p = tmp_path / "a.bin"
    np.c_[a, np.zeros(len(a), np.float32)].tofile(p)
    np.testing.assert_array_equal(fpps.read_cloud(p), a)
    with pytest.raises(fpps.IoError):
        fpps.read_cloud(tmp_path / "missing.bin")
    (tmp_path / "bad.bin").write_bytes(b"123")
    with pytest.raises(OSError, match="bad.bin"):
        fpps.read_cloud(tmp_path / "bad.bin")


def test_module_reports_backends_devices_and_version():
    assert {"flann", "cpu"} <= set(fpps.backends())
    assert isinstance(fpps.devices(), str) and fpps.devices()
    assert fpps.__version__[0].isdigit()
    # One version, CMakeLists.txt's project(): the package's metadata, the compiled core, the tool.
    assert fpps.__version__ == fpps._fpps.__version__
    import pathlib, subprocess, sys
    command = pathlib.Path(sys.executable).parent / "fpps"
    r = subprocess.run([str(command), "--version"], capture_output=True, text=True, check=True)
    assert r.stdout == f"fpps {fpps.__version__}\n"


def test_fitness_is_read_lazily_and_only_for_the_latest_alignment():
    target = street(seed=8)
    icp = fpps.IterativeClosestPoint("cpu")
    icp.set_target(target)
    src = moved(target[::2], np.linalg.inv(motion()))
    first = icp.align(src)
    f = first.fitness
    assert f == first.fitness and 0 <= f < 0.01  # cached
    stale = icp.align(src)
    icp.align(src)
    with pytest.raises(RuntimeError, match="before the next align"):
        stale.fitness
    assert first.fitness == f  # read before: kept


def test_opencl_is_in_the_wheel_where_data_is_required():
    """CI (FPPS_REQUIRE_DATA=1) builds the wheel with OpenCL: its opencl cases must not vanish."""
    if os.environ.get("FPPS_REQUIRE_DATA") == "1":
        assert "opencl" in fpps.backends(), f"the wheel was built without OpenCL: {fpps.backends()}"


@pytest.mark.parametrize("kwargs,match", [
    (dict(threads=0), "threads"),
    (dict(normal_radius=0, method="point-to-plane"), "normal radius|normal_radius"),
    (dict(normal_radius=-0.5, method="point-to-plane"), "normal radius|normal_radius"),
    (dict(huber=-1, method="point-to-plane"), "Huber|huber"),
    (dict(normal_neighbors=2, method="point-to-plane"), "normal neighbors"),
    (dict(gicp_neighbors=2, method="gicp"), "GICP needs 3 to 1000 neighbours"),
])
def test_more_bad_settings_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fpps.align(street(), street(), **kwargs)


def test_align_before_a_target_is_an_error():
    icp = fpps.IterativeClosestPoint("cpu")
    with pytest.raises((ValueError, RuntimeError), match="target"):
        icp.align(street())


def test_evaluate_refuses_trajectories_of_different_lengths():
    poses = np.tile(np.eye(4), (5, 1, 1))
    with pytest.raises(ValueError, match="same length"):
        fpps.evaluate(poses, poses[:3])


def test_missing_sequence_folders_are_io_errors(tmp_path):
    with pytest.raises(fpps.IoError, match="nowhere"):
        fpps.read_sequence(str(tmp_path / "nowhere"))
    with pytest.raises(fpps.IoError, match="nowhere"):
        fpps.find_sequences(str(tmp_path / "nowhere"))


def test_defaults_are_the_settings_structs():
    """The defaults every front end shows come from one struct (include/fpps/icp_settings.h)."""
    import inspect

    paper, odometry = fpps._fpps.Settings(), fpps._fpps.Settings.odometry()
    assert (paper.max_correspondence_distance, paper.max_iterations, paper.transformation_epsilon,
            paper.method) == (1.0, 50, 1e-5, "point-to-point")  # the paper's protocol
    assert odometry.method == "point-to-plane"
    for front, s in [(fpps.align, paper), (fpps.IterativeClosestPoint, paper), (fpps.Odometry, odometry),
                     (fpps.Localizer, odometry)]:
        shown = {n: p.default for n, p in inspect.signature(front).parameters.items() if hasattr(s, n)}
        assert len(shown) >= 5, (front, shown)
        for name, default in shown.items():
            assert default == getattr(s, name), (front, name)
    # The paper's 4096 samples: the C++ options' (kPaperSample), not a literal of Python's.
    sample = inspect.signature(fpps.Odometry).parameters["sample"].default
    assert sample == fpps._fpps.OdometryOptions().sample == fpps._fpps.LocalizerOptions().sample == 4096
    assert fpps._fpps.METHODS == ["point-to-point", "point-to-plane", "gicp", "symmetric"]
    with pytest.raises(ValueError, match="'point-to-point', 'point-to-plane', 'gicp' or 'symmetric', got 'plane'"):
        paper.method = "plane"
