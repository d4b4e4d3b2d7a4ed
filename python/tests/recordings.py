"""Recordings written with rosbags' own writers, from point arrays: what a robot's drivers record."""
import pathlib

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

POINTCLOUD2 = "sensor_msgs/msg/PointCloud2"
# Velodyne's ROS driver (PointXYZIRT): x y z, 4 bytes of padding, intensity, ring, time; 32 bytes a point.
VELODYNE = [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 16, 7), ("ring", 20, 4), ("time", 24, 7)]
VELODYNE_STEP = 32
_NUMPY = {2: "u1", 4: "<u2", 6: "<u4", 7: "<f4", 8: "<f8"}


def azimuth_times(points):
    """Seconds within a 0.1 s sweep that starts and ends behind the sensor (KITTI's HDL-64E)."""
    return (0.05 * (1.0 - np.arctan2(points[:, 1], points[:, 0]) / np.pi)).astype(np.float32)


def pack(points, layout=VELODYNE, step=VELODYNE_STEP, values=None):
    """Records of `layout` ((name, offset, datatype) each) with x y z from points; other fields from
    `values` (name -> array), else intensity from column 3, ring 0, time by azimuth."""
    values = dict(values or {})
    values.setdefault("x", points[:, 0])
    values.setdefault("y", points[:, 1])
    values.setdefault("z", points[:, 2])
    values.setdefault("intensity", points[:, 3] if points.shape[1] > 3 else np.zeros(len(points)))
    values.setdefault("ring", np.zeros(len(points)))
    values.setdefault("time", azimuth_times(points))
    dtype = np.dtype({"names": [n for n, _, _ in layout], "formats": [_NUMPY[t] for _, _, t in layout],
                      "offsets": [o for _, o, _ in layout], "itemsize": step})
    rec = np.zeros(len(points), dtype)
    for name, _, _ in layout:
        rec[name] = values[name]
    return rec


def with_missing_returns(points, every=37):
    """The points with a NaN return after every `every`-th and a (0, 0, 0) one after every other."""
    out = []
    for i in range(0, len(points), every):
        out.append(points[i:i + every])
        gap = np.zeros((1, points.shape[1]), points.dtype)
        if (i // every) % 2 == 0:
            gap[0, :3] = np.nan
        out.append(gap)
    return np.concatenate(out)


def message(typestore, records, stamp_ns, height=1, row_padding=0, layout=VELODYNE, step=VELODYNE_STEP,
            bigendian=False, ros1=False):
    t = typestore.types
    width = len(records) // height
    rows = records.view(np.uint8).reshape(height, width * step)
    data = np.concatenate([rows, np.zeros((height, row_padding), np.uint8)], axis=1).reshape(-1)
    stamp = t["builtin_interfaces/msg/Time"](sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000))
    header = (t["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id="velodyne") if ros1
              else t["std_msgs/msg/Header"](stamp=stamp, frame_id="velodyne"))
    fields = [t["sensor_msgs/msg/PointField"](name=n, offset=o, datatype=d, count=1) for n, o, d in layout]
    return t[POINTCLOUD2](header=header, height=height, width=width, fields=fields, is_bigendian=bigendian,
                          point_step=step, row_step=width * step + row_padding, data=data, is_dense=False)


def write(path, kind, frames, topic="/velodyne_points", stamps=None, extra_topics=(), organized=0, times=None,
          layout=VELODYNE):
    """Writes `frames` (point arrays: x y z [intensity]) as PointCloud2 on `topic` (or each of a list) into a recording of
    `kind`: "ros1" (a .bag), "sqlite3" or "mcap" (a ROS 2 bag folder). organized=H lays each scan out
    as H rows (padded with NaN returns), with row padding. extra_topics: (topic, msgtype) pairs of
    std_msgs/String. times: each frame's per-point capture times (default: by azimuth); layout: the
    fields written (VELODYNE's, or fewer). Returns the recording's path."""
    path = pathlib.Path(path)
    ros1 = kind == "ros1"
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    stamps = stamps if stamps is not None else [1_300_000_000_000_000_000 + 100_000_000 * i for i in range(len(frames))]
    writer = Writer1(path) if ros1 else Writer2(path, version=8, storage_plugin=(
        StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3))
    with writer:
        conns = [writer.add_connection(t, POINTCLOUD2, typestore=store) for t in ([topic] if isinstance(topic, str) else topic)]
        others = [writer.add_connection(t, "std_msgs/msg/String", typestore=store) for t in extra_topics]
        for k, (points, stamp) in enumerate(zip(frames, stamps)):
            records = pack(points, layout, values=None if times is None else {"time": times[k]})
            height, padding = 1, 0
            if organized:
                height, padding = organized, 12
                width = -(-len(records) // height)
                full = pack(np.full((height * width, 4), np.nan, np.float32), layout)  # concatenate drops padding
                full[:len(records)] = records
                records = full
            msg = message(store, records, stamp, height, padding, layout=layout, ros1=ros1)
            data = store.serialize_ros1(msg, POINTCLOUD2) if ros1 else store.serialize_cdr(msg, POINTCLOUD2)
            for conn in conns:
                writer.write(conn, stamp, data)
            for other in others:
                text = store.types["std_msgs/msg/String"](data=f"frame {k}")
                raw = (store.serialize_ros1(text, "std_msgs/msg/String") if ros1
                       else store.serialize_cdr(text, "std_msgs/msg/String"))
                writer.write(other, stamp, raw)
    return path
