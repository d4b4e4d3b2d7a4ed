"""sensor_msgs/PointCloud2 decoded from its own field table, with NumPy (no per-point Python).

Any field offsets, point_step with padding, row_step with padding, organized (height > 1) or not;
x y z as float32 or float64; intensity, ring and per-point time under the drivers' usual names.
Returns with no position (NaN) or at the sensor's origin ((0, 0, 0), how organized drivers such as
Ouster's write a missing return) are not points.
"""
from typing import NamedTuple, Optional

import numpy as np

from ._fpps import IoError

# PointField.datatype -> NumPy type (little-endian).
_TYPES = {1: "i1", 2: "u1", 3: "<i2", 4: "<u2", 5: "<i4", 6: "<u4", 7: "<f4", 8: "<f8"}
_INTENSITY = ("intensity", "reflectivity", "i")
_RING = ("ring", "channel", "line")
# Velodyne's driver: time (float32 s from the sweep's start); Ouster: t (uint32 ns); Hesai, Livox and
# others: timestamp (float64 s or uint64 ns, absolute).
_TIME = ("time", "t", "timestamp", "time_stamp", "offset_time")


class Scan(NamedTuple):
    stamp_ns: int
    points: np.ndarray  # (N, 3) float32
    times: Optional[np.ndarray]  # (N,) float64, s from the sweep's first point; None without a time field
    intensity: Optional[np.ndarray]  # (N,) float32
    ring: Optional[np.ndarray]  # (N,) int32


def _columns(msg, name):
    """Each field as a flat array, read in place through strides (a copy only across row padding)."""
    if msg.is_bigendian:
        raise IoError(f"fpps: {name}: big-endian PointCloud2 is not supported (is_bigendian is set)")
    have = [f.name for f in msg.fields]
    if len(set(have)) != len(have):
        raise IoError(f"fpps: {name}: PointCloud2 fields repeat a name: {', '.join(have)}")
    missing = [a for a in "xyz" if a not in have]
    if missing:
        raise IoError(f"fpps: {name}: PointCloud2 has no {', '.join(missing)} field (fields: {', '.join(have)})")
    height, width, step, row = int(msg.height), int(msg.width), int(msg.point_step), int(msg.row_step)
    if row < width * step:
        raise IoError(f"fpps: {name}: PointCloud2 row_step {row} is less than width {width} x point_step {step}")
    data = np.frombuffer(memoryview(msg.data), dtype=np.uint8)
    if data.size < height * row:
        raise IoError(f"fpps: {name}: PointCloud2 holds {data.size} bytes of data, {height} rows of {row} "
                      f"(height x row_step = {height * row}) expected")
    columns = {}
    for f in msg.fields:
        if int(f.datatype) not in _TYPES:
            raise IoError(f"fpps: {name}: PointCloud2 field {f.name!r} has unknown datatype {int(f.datatype)}")
        dtype = np.dtype(_TYPES[int(f.datatype)])
        if int(f.offset) + dtype.itemsize * max(int(f.count), 1) > step:
            raise IoError(f"fpps: {name}: PointCloud2 field {f.name!r} (offset {int(f.offset)}) runs past "
                          f"point_step {step}")
        if f.name in "xyz" and int(f.count) > 1:
            raise IoError(f"fpps: {name}: PointCloud2 field {f.name!r} has a count over 1")
        if height * width:
            columns[f.name] = np.ndarray((height, width), dtype, data, int(f.offset), (row, step)).reshape(-1)
        else:
            columns[f.name] = np.empty(0, dtype)
    return columns


def _first(columns, names):
    for n in names:
        if n in columns:
            return columns[n]
    return None


def _relative_seconds(t, name):
    """Seconds from the earliest point: a span over 10 s cannot be one sweep in seconds, so it is nanoseconds."""
    if t.size == 0:
        return t.astype(np.float64)
    start = t.min()  # NaN where any is
    rel = t.astype(np.float64)
    rel -= start
    span = rel.max()
    if not (np.isfinite(start) and np.isfinite(span)):
        raise IoError(f"fpps: {name}: PointCloud2 has non-finite per-point times")
    if span > 10.0:
        rel *= 1e-9
    return rel


def stamp_ns(msg, fallback: int = 0) -> int:
    """The header's stamp in nanoseconds (`fallback`, e.g. the recording's receive time, where it is zero)."""
    s = msg.header.stamp
    ns = int(s.sec) * 1_000_000_000 + int(getattr(s, "nanosec", getattr(s, "nsec", 0)))
    return ns if ns else int(fallback)


def decode_pointcloud2(msg, name: str = "PointCloud2", fallback_stamp_ns: int = 0, extras: bool = True) -> Scan:
    """A deserialized sensor_msgs/PointCloud2 as a Scan; fpps.IoError naming `name` when malformed.
    extras=False leaves intensity and ring out (None)."""
    columns = _columns(msg, name)
    # Contiguous copies first: each later pass then reads 4 bytes a point, not a record's cache lines.
    x, y, z = (np.ascontiguousarray(columns[a]) for a in "xyz")
    keep = np.isfinite(x) & np.isfinite(y) & np.isfinite(z) & ((x != 0) | (y != 0) | (z != 0))
    every = bool(keep.all())
    points = np.empty((x.size if every else int(np.count_nonzero(keep)), 3), np.float32)
    for k, c in enumerate((x, y, z)):
        points[:, k] = c if every else c[keep]

    def kept(c):
        return c if every else c[keep]

    time = _first(columns, _TIME)
    times = _relative_seconds(kept(np.ascontiguousarray(time)), name) if time is not None else None
    intensity = _first(columns, _INTENSITY) if extras else None
    ring = _first(columns, _RING) if extras else None
    return Scan(stamp_ns(msg, fallback_stamp_ns), points, times,
                kept(intensity).astype(np.float32) if intensity is not None else None,
                kept(ring).astype(np.int32) if ring is not None else None)
