"""What reading a recording costs beside registering it: per message, rosbags' read and
deserialization, fpps's PointCloud2 decoding (as the fpps command does it: points and times), and
fpps.Odometry.register on the decoded points (the default odometry, cpu backend).

    python bench/recording_decode.py [RECORDING --topic T]

Without a recording it writes an MCAP bag of the shared raw drive's frames (Velodyne layout, NaN
returns between the points) to a temporary folder. Needs `pip install .` (fpps, rosbags).
"""
import argparse
import os
import pathlib
import sys
import tempfile
import time

import numpy as np

import fpps
from fpps.pointcloud2 import decode_pointcloud2

ROOT = pathlib.Path(__file__).resolve().parents[1]


def sample_recording(folder):
    sys.path.insert(0, str(ROOT / "python" / "tests"))
    from recordings import with_missing_returns, write

    data = pathlib.Path(os.environ.get("FPPS_DATA_DIR") or ROOT.parent / "shared" / "data")
    scans = sorted((data / "kitti_raw_0005" / "sequences" / "00" / "velodyne").glob("*.bin"))
    if not scans:
        sys.exit(f"no scans under {data}/kitti_raw_0005: set FPPS_DATA_DIR or give a recording")
    frames = [with_missing_returns(np.fromfile(s, np.float32).reshape(-1, 4)) for s in scans]
    return write(pathlib.Path(folder) / "raw_drive", "mcap", frames)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording", nargs="?")
    ap.add_argument("--topic")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = args.recording or sample_recording(tmp)
        read, decode, register, points = [], [], [], []
        odometry = fpps.Odometry("cpu")
        with fpps.Recording(path, args.topic, extras=False) as rec:
            reader = rec._reader
            t = time.perf_counter()
            for conn, stamp, raw in reader.messages(connections=rec._connections):
                msg = reader.deserialize(raw, conn.msgtype)
                t1 = time.perf_counter()
                scan = decode_pointcloud2(msg, str(path), stamp, extras=False)
                t2 = time.perf_counter()
                odometry.register(scan.points, scan.times)
                t3 = time.perf_counter()
                read.append(t1 - t), decode.append(t2 - t1), register.append(t3 - t2), points.append(len(scan.points))
                t = time.perf_counter()
    ms = lambda v: 1e3 * float(np.median(v[1:]))  # the first frame registers nothing
    print(f"{path}: {len(points)} messages, median {int(np.median(points))} points")
    print(f"median per message: read + deserialize {ms(read):.2f} ms, decode {ms(decode):.2f} ms, "
          f"register {ms(register):.2f} ms")
    print(f"decode / register: {ms(decode) / ms(register):.3f} (target < 0.10)")


if __name__ == "__main__":
    main()
