"""PointCloud2 decoding from the message's own field table (no recording needed)."""
from types import SimpleNamespace

import numpy as np
import pytest

import fpps

_CODES = {"u1": 2, "<u2": 4, "<u4": 6, "<f4": 7, "<f8": 8}  # PointField datatypes


def msg(columns, step, height=1, row_padding=0, bigendian=False, stamp=(12, 5)):
    """A PointCloud2-like message from name -> (offset, NumPy type, values)."""
    n = len(next(iter(columns.values()))[2])
    width = n // height
    dtype = np.dtype({"names": list(columns), "formats": [t for _, t, _ in columns.values()],
                      "offsets": [o for o, _, _ in columns.values()], "itemsize": step})
    rec = np.zeros(n, dtype)
    for name, (_, _, v) in columns.items():
        rec[name] = v
    rows = rec.view(np.uint8).reshape(height, width * step)
    data = np.concatenate([rows, np.full((height, row_padding), 0xAB, np.uint8)], axis=1).reshape(-1)
    fields = [SimpleNamespace(name=k, offset=o, datatype=_CODES[t], count=1) for k, (o, t, _) in columns.items()]
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=stamp[0], nanosec=stamp[1])),
                           height=height, width=width, fields=fields, is_bigendian=bigendian, point_step=step,
                           row_step=width * step + row_padding, data=data, is_dense=False)


def xyz(n=8, seed=0):
    return np.random.default_rng(seed).uniform(-30, 30, (n, 3)).astype(np.float32)


def test_float64_coordinates_and_padding_between_points():
    p = xyz()
    scan = fpps.decode_pointcloud2(msg({"x": (8, "<f8", p[:, 0]), "y": (16, "<f8", p[:, 1]), "z": (24, "<f8", p[:, 2]),
                                        "intensity": (0, "<f4", np.arange(8))}, step=40))
    assert scan.points.dtype == np.float32 and np.array_equal(scan.points, p)
    assert np.array_equal(scan.intensity, np.arange(8, dtype=np.float32))
    assert scan.stamp_ns == 12_000_000_005 and scan.times is None and scan.ring is None


def test_organized_rows_with_padding_and_missing_returns():
    p = xyz(12)
    p[1] = 0.0  # Ouster's missing return
    p[6] = np.nan
    p[7, 2] = np.inf
    m = msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]), "z": (8, "<f4", p[:, 2])}, step=16, height=3,
            row_padding=7)
    scan = fpps.decode_pointcloud2(m)
    keep = [i for i in range(12) if i not in (1, 6, 7)]
    assert np.array_equal(scan.points, p[keep])


def test_a_point_off_the_origin_on_one_axis_is_kept():
    p = np.array([[0, 0, 1.5], [0, 0, 0], [0, -2, 0]], np.float32)
    scan = fpps.decode_pointcloud2(msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]),
                                        "z": (8, "<f4", p[:, 2])}, step=12))
    assert np.array_equal(scan.points, p[[0, 2]])


@pytest.mark.parametrize("name,dtype,values,expected", [
    ("time", "<f4", [0.0, 0.05, 0.099], [0.0, 0.05, 0.099]),  # Velodyne: s from the sweep's start
    ("t", "<u4", [1_000_000, 51_000_000, 100_000_000], [0.0, 0.05, 0.099]),  # Ouster: ns
    ("timestamp", "<f8", [1.7e9 + 0.5, 1.7e9 + 0.55, 1.7e9 + 0.599], [0.0, 0.05, 0.099]),  # Hesai: absolute s
])
def test_per_point_times_in_their_usual_names_and_units(name, dtype, values, expected):
    p = xyz(3)
    scan = fpps.decode_pointcloud2(msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]), "z": (8, "<f4", p[:, 2]),
                                        name: (16, dtype, np.array(values))}, step=24))
    assert scan.times == pytest.approx(expected, abs=1e-6)


def test_absolute_nanoseconds_as_float64():
    p = xyz(3)
    t = 1.7e18 + np.array([0, 5e7, 9.9e7])
    scan = fpps.decode_pointcloud2(msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]), "z": (8, "<f4", p[:, 2]),
                                        "timestamp": (16, "<f8", t)}, step=24))
    assert scan.times == pytest.approx([0.0, 0.05, 0.099], abs=1e-6)


def test_times_follow_the_points_kept():
    p = xyz(4)
    p[2] = np.nan
    scan = fpps.decode_pointcloud2(msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]), "z": (8, "<f4", p[:, 2]),
                                        "time": (12, "<f4", np.array([0.01, 0.02, 0.0, 0.04]))}, step=16))
    assert scan.times == pytest.approx([0.0, 0.01, 0.03], abs=1e-7)


def good(**changes):
    p = xyz(4)
    m = msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]), "z": (8, "<f4", p[:, 2])}, step=12)
    for k, v in changes.items():
        setattr(m, k, v)
    return m


@pytest.mark.parametrize("changes,words", [
    ({"is_bigendian": True}, "big-endian"),
    ({"row_step": 20}, "row_step 20 is less than"),
    ({"height": 2}, "holds 48 bytes of data"),
    ({"point_step": 8, "row_step": 32}, "runs past point_step 8"),
])
def test_malformed_messages_are_refused_by_name(changes, words):
    with pytest.raises(fpps.IoError, match=words) as e:
        fpps.decode_pointcloud2(good(**changes), "drive.bag (/points, message 3)")
    assert "drive.bag (/points, message 3)" in str(e.value)


def test_a_cloud_without_z_names_its_fields():
    m = good()
    m.fields = m.fields[:2]
    with pytest.raises(fpps.IoError, match=r"no z field \(fields: x, y\)"):
        fpps.decode_pointcloud2(m)


def test_an_empty_or_all_missing_message_has_no_points():
    p = np.zeros((5, 3), np.float32)
    m = msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]), "z": (8, "<f4", p[:, 2])}, step=12)
    assert fpps.decode_pointcloud2(m).points.shape == (0, 3)
    m.height = m.width = 0
    m.data = np.zeros(0, np.uint8)
    assert fpps.decode_pointcloud2(m).points.shape == (0, 3)


def test_non_finite_times_are_refused():
    p = xyz(3)
    m = msg({"x": (0, "<f4", p[:, 0]), "y": (4, "<f4", p[:, 1]), "z": (8, "<f4", p[:, 2]),
             "time": (12, "<f4", np.array([0.0, np.nan, 0.05]))}, step=16)
    with pytest.raises(fpps.IoError, match="non-finite per-point times"):
        fpps.decode_pointcloud2(m)
