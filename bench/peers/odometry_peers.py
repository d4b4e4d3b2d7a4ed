#!/usr/bin/env python3
"""fpps odometry's default beside KISS-ICP and GenZ-ICP (their default configs) on KITTI-layout sequences.

One Markdown table, a row per sequence and engine: KITTI's drift (translation, rotation), the ATE
(all three scored by `fpps eval` against the sequence's poses) and the median and p99 time a frame
(fpps: its --csv latency; the peers: their register_frame call, timed here, loading excluded).
The peers' Velodyne poses go into the camera frame with calib.txt's Tr, as fpps's do.

    PYTHON -m pip install kiss-icp genz-icp
    PYTHON bench/peers/odometry_peers.py [--fpps build/fpps] NAME=SEQUENCE_DIR ... [-- fpps options]
"""
import argparse
import pathlib
import re
import subprocess
import sys
import tempfile
import time

import numpy as np


def read_tr(calib: pathlib.Path) -> np.ndarray:
    tr = np.eye(4)
    for line in calib.read_text().splitlines():
        if line.startswith("Tr:"):
            tr[:3, :] = np.array(line.split()[1:], float).reshape(3, 4)
    return tr


def write_camera_poses(path, velodyne, tr, first):
    rows = [(first @ tr @ v @ np.linalg.inv(tr))[:3, :].ravel() for v in velodyne]
    np.savetxt(path, np.array(rows), fmt="%.9e")


def peer(name):
    """A fresh odometry of KISS-ICP or GenZ-ICP with its defaults: register(points) -> world <- sensor."""
    if name == "KISS-ICP":
        import kiss_icp
        from kiss_icp.config import load_config
        from kiss_icp.kiss_icp import KissICP
        odometry, version = KissICP(load_config(None)), kiss_icp.__version__
    else:
        import genz_icp
        from genz_icp.config import load_config
        from genz_icp.genz_icp import GenZICP
        odometry, version = GenZICP(load_config(None)), getattr(genz_icp, "__version__", "?")

    def register(points):
        odometry.register_frame(points, np.empty(0))
        return np.asarray(odometry.last_pose)

    return register, f"{name} {version}"


def run_peer(name, scans):
    register, label = peer(name)
    poses, ms = [], []
    for scan in scans:
        points = np.fromfile(scan, np.float32).reshape(-1, 4)[:, :3].astype(np.float64)
        start = time.perf_counter()
        poses.append(register(points).copy())
        ms.append(1e3 * (time.perf_counter() - start))
    return label, poses, ms[1:]  # the first scan only starts the map


def scores(fpps, poses, gt):
    out = subprocess.run([fpps, "eval", "--poses", poses, "--gt", gt], capture_output=True, text=True,
                         check=True).stdout

    def find(pattern, unit):
        m = re.search(pattern, out)
        return f"{float(m.group(1)):.3g}{unit}" if m else "n/a"

    return (find(r"translation ([0-9.eE+-]+) %", " %"), find(r"rotation ([0-9.eE+-]+) deg/m", " °/m"),
            find(r"error [(]RMSE[)] ([0-9.eE+-]+) m", " m"))


def row(sequence, engine, poses, gt, ms, fpps, note=""):
    drift, rotation, ate = scores(fpps, poses, gt)
    print(f"| {sequence} | {engine} | {drift} | {rotation} | {ate} | {np.median(ms):.3g} | "
          f"{np.percentile(ms, 99):.3g} | {note} |", flush=True)


def main():
    argv = sys.argv[1:]
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[:argv.index("--")] if "--" in argv else argv
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fpps", default=str(pathlib.Path(__file__).resolve().parents[2] / "build" / "fpps"))
    p.add_argument("--peers", default="KISS-ICP,GenZ-ICP")
    p.add_argument("sequences", nargs="+", help="NAME=SEQUENCE_DIR (KITTI layout, poses/NN.txt beside it)")
    a = p.parse_args(argv)
    print("| sequence | engine | drift | rotation | ATE | median ms / frame | p99 ms | |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as work:
        for k, item in enumerate(a.sequences):
            name, seq = item.split("=", 1)
            seq = pathlib.Path(seq).resolve()
            gt = seq.parent.parent / "poses" / f"{seq.name}.txt"
            scans = sorted((seq / "velodyne").glob("*.bin"))
            out, csv = f"{work}/fpps{k}.txt", f"{work}/fpps{k}.csv"
            r = subprocess.run([a.fpps, "odometry", str(seq), "--poses", out, "--csv", csv] + extra,
                               capture_output=True, text=True)
            if r.returncode:
                print(f"| {name} | fpps | failed: {r.stderr.strip().splitlines()[-1]} | | | | | |", flush=True)
            else:
                header = open(csv).readline().strip().split(",")
                ms = np.genfromtxt(csv, delimiter=",", skip_header=1, usecols=header.index("latency_ms"))
                unregistered = re.search(r"(\d+) not \(posed by the prediction\)", r.stdout)
                row(name, "fpps " + (" ".join(extra) or "(default)"), out, str(gt), np.atleast_1d(ms), a.fpps,
                    f"{unregistered.group(1)} frames not registered" if unregistered else "")
            tr, first = read_tr(seq / "calib.txt"), np.eye(4)
            first[:3, :] = np.loadtxt(gt, max_rows=1).reshape(3, 4)
            for peer_name in filter(None, a.peers.split(",")):
                label, poses, ms = run_peer(peer_name, scans)
                path = f"{work}/{peer_name}{k}.txt"
                write_camera_poses(path, poses, tr, first)
                row(name, label, path, str(gt), ms, a.fpps)


if __name__ == "__main__":
    main()
