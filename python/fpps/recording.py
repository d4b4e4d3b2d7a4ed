"""ROS recordings: a ROS 1 bag (.bag), a ROS 2 bag (its folder, sqlite3 or MCAP storage, or the
.db3/.mcap file itself) or a bare .mcap, read with the `rosbags` package (pure Python, no ROS)."""
import pathlib
from typing import Iterator, Optional, Tuple

import numpy as np

from ._fpps import IoError
from .pointcloud2 import Scan, decode_pointcloud2

_POINTCLOUD2 = ("sensor_msgs/msg/PointCloud2", "sensor_msgs/PointCloud2")
_SUFFIXES = (".bag", ".mcap", ".db3")


def is_recording(path) -> bool:
    """Names a recording: a .bag, .mcap or .db3 file, or a folder with a ROS 2 metadata.yaml."""
    p = pathlib.Path(path)
    return (p.is_dir() and (p / "metadata.yaml").is_file()) or p.suffix in _SUFFIXES


def _fail(path, err) -> IoError:
    detail = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
    return IoError(f"fpps: {path}: cannot read the recording ({type(err).__name__}: {detail})")


class Recording:
    """The PointCloud2 messages of one topic of a recording, as Scans, in the recording's order.

    topic=None takes the recording's only PointCloud2 topic; none, several, a missing one or one of
    another type is an fpps.IoError that names the PointCloud2 topics the recording has; so is a
    message that cannot be read or decoded, when it is reached.
    Use as a context manager (or call close()).
    """

    def __init__(self, path, topic: Optional[str] = None, extras: bool = True):
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        self.path = pathlib.Path(path)
        self.extras = extras  # False: Scans without intensity and ring
        if not self.path.exists():
            raise IoError(f"fpps: {self.path}: no such recording")
        if not is_recording(self.path):
            raise IoError(f"fpps: {self.path}: not a recording (a .bag, .mcap or .db3 file, or a ROS 2 bag folder)")
        try:
            self._reader = AnyReader([self.path], default_typestore=get_typestore(Stores.LATEST))
            self._reader.open()
        except Exception as err:  # rosbags' errors, and the storage's own (sqlite3, zstd, struct)
            raise _fail(self.path, err) from None
        try:
            self.topic, self._connections = self._choose(topic)
        except BaseException:
            self.close()
            raise
        self.count = sum(c.msgcount for c in self._connections)

    def _choose(self, topic):
        conns = self._reader.connections
        clouds = sorted({c.topic for c in conns if c.msgtype in _POINTCLOUD2})
        listed = ", ".join(clouds) if clouds else "none"
        if topic is None:
            if len(clouds) != 1:
                what = "no" if not clouds else "several"
                raise IoError(f"fpps: {self.path} has {what} sensor_msgs/PointCloud2 topics (PointCloud2 topics: "
                              f"{listed}){': choose one with --topic' if clouds else ''}")
            topic = clouds[0]
        chosen = [c for c in conns if c.topic == topic]
        if not chosen:
            raise IoError(f"fpps: {self.path} has no topic {topic} (PointCloud2 topics: {listed})")
        other = {c.msgtype for c in chosen} - set(_POINTCLOUD2)
        if other:
            raise IoError(f"fpps: {self.path}: topic {topic} is {', '.join(sorted(other))}, not "
                          f"sensor_msgs/PointCloud2 (PointCloud2 topics: {listed})")
        return topic, chosen

    def __iter__(self) -> Iterator[Scan]:
        read = 0
        try:
            for conn, received_ns, raw in self._reader.messages(connections=self._connections):
                msg = self._reader.deserialize(raw, conn.msgtype)
                yield decode_pointcloud2(msg, f"{self.path} ({self.topic}, message {read})", received_ns, self.extras)
                read += 1
        except IoError:
            raise
        except Exception as err:
            raise _fail(self.path, err) from None
        if read != self.count:
            raise IoError(f"fpps: {self.path}: topic {self.topic} lists {self.count} messages but {read} could be "
                          f"read (a truncated recording?)")

    def close(self) -> None:
        if getattr(self, "_reader", None) is not None:
            self._reader.close()
            self._reader = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_recording(path, topic: Optional[str] = None) -> Iterator[Tuple[int, np.ndarray]]:
    """Iterates (stamp_ns, points) over a recording's PointCloud2 topic: points an (N, 3) float32 array
    without NaN or (0, 0, 0) returns, stamp_ns the header's stamp (the receive time where it is zero).
    Recording(path, topic) gives per-point times, intensity and ring as well."""
    with Recording(path, topic) as rec:
        for scan in rec:
            yield scan.stamp_ns, scan.points

