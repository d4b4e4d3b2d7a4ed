"""The writing side of the C++ tool's frame stream (include/fpps/frame_stream.h: the format)."""
import struct

import numpy as np

_MAGIC = b"FPPSFS01"
_HAS_TIMES = 1


def write_header(out, frames: int, name: str) -> None:
    encoded = name.encode("utf-8")[:4096]
    out.write(_MAGIC + struct.pack("<QI", int(frames), len(encoded)) + encoded)


def write_frame(out, stamp_ns: int, points: np.ndarray, times=None) -> None:
    """points: (N, 3); times: (N,) capture times in seconds, or None."""
    xyz = np.ascontiguousarray(points[:, :3], dtype="<f4")
    flags = 0 if times is None else _HAS_TIMES
    out.write(struct.pack("<qQII", int(stamp_ns), xyz.shape[0], flags, 0))
    out.write(memoryview(xyz).cast("B"))
    if times is not None:
        out.write(memoryview(np.ascontiguousarray(times, dtype="<f4")).cast("B"))
