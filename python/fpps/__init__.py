"""fpps: PCL-compatible ICP point-cloud registration on the CPU, OpenCL devices and FPGAs.

Clouds are NumPy arrays of shape (N, 3) or (N, 4) (KITTI's x y z reflectance),
float32 or float64; float32 C-contiguous arrays are read without a copy.
Transformations are 4 x 4 float64 arrays mapping source points onto the target.

    import fpps
    result = fpps.align(source, target)        # the paper's settings
    print(result.transformation, result.converged, result.rmse)
"""
import os
from typing import List, Optional

import numpy as np

from . import _fpps
from ._fpps import IoError, Result, Sequence, backends, devices, find_sequences, read_sequence
from .pointcloud2 import Scan, decode_pointcloud2
from .recording import Recording, read_recording

__all__ = ["align", "IterativeClosestPoint", "Odometry", "Localizer", "Result", "Sequence", "IoError", "read_cloud",
           "read_sequence", "find_sequences", "read_recording", "Recording", "Scan", "decode_pointcloud2",
           "random_sample", "evaluate", "to_camera_poses", "devices", "backends", "__version__"]

try:
    from importlib.metadata import version as _version

    __version__ = _version("fpps")
except Exception:  # not installed as a distribution (a build tree): the compiled core's, the same project()
    __version__ = _fpps.__version__

# The defaults, from the one settings struct (include/fpps/icp_settings.h): the paper's protocol for
# align and IterativeClosestPoint, odometry's measured best (point-to-plane) for Odometry and Localizer.
_PAPER = _fpps.Settings()
_ODOMETRY = _fpps.Settings.odometry()
_ODOMETRY_OPTIONS = _fpps.OdometryOptions()  # the sample size and map options as `fpps odometry` has them


def _settings(max_correspondence_distance, max_iterations, transformation_epsilon, method, normal_radius, huber,
              anderson=_PAPER.anderson, normal_neighbors=_PAPER.normal_neighbors, gicp_neighbors=_PAPER.gicp_neighbors,
              base=_fpps.Settings):
    s = base()  # each value checked in C++: a bad one raises ValueError naming it; the rest base's
    s.max_correspondence_distance = float(max_correspondence_distance)
    s.max_iterations = int(max_iterations)
    s.transformation_epsilon = float(transformation_epsilon)
    s.method = method
    s.normal_radius = float(normal_radius)
    s.huber = float(huber)
    s.anderson = int(anderson)
    s.normal_neighbors = int(normal_neighbors)
    s.gicp_neighbors = int(gicp_neighbors)
    return s


def _set_given(options, convert, **values):
    """Sets each of `values` that is not None on `options`, converted: None keeps the C++ default."""
    for name, value in values.items():
        if value is not None:
            setattr(options, name, convert(value))


def _backend_options(device, search, threads, kernel_dir=None):
    o = _fpps.BackendOptions()
    if kernel_dir is not None:
        o.kernel_dir = str(kernel_dir)
    if device is not None:
        o.device = device
    if search is not None:
        o.search = search  # checked by the C++ (checkBackendOptions) with the other choices
    if threads is not None:
        if int(threads) < 1:
            raise ValueError("fpps: threads must be >= 1")
        o.threads = int(threads)
    return o


class IterativeClosestPoint:
    """ICP with a kept target, for repeated alignment (the C++ class's results).

    backend: "cpu" (default, or $FPPS_BACKEND), "flann", "opencl", "xrt".
    Settings default to the paper's: 1.0 m, 50 iterations, epsilon 1e-5,
    point-to-point; method="symmetric" is Rusinkiewicz's symmetric point-to-plane (both clouds' normals),
    method="gicp" Generalized-ICP, each point's covariance from its gicp_neighbors
    nearest points. anderson=M (0: off) accelerates the iteration over the last M
    steps (fewer iterations, not PCL's counts). device/search/threads/kernel_dir choose the OpenCL device,
    the opencl search ("grid" or "brute"), CPU threads and a folder of kernel
    sources to build instead of the embedded ones.
    """

    def __init__(self, backend: Optional[str] = None, *,
                 max_correspondence_distance: float = _PAPER.max_correspondence_distance,
                 max_iterations: int = _PAPER.max_iterations,
                 transformation_epsilon: float = _PAPER.transformation_epsilon, method: str = _PAPER.method,
                 normal_radius: float = _PAPER.normal_radius, normal_neighbors: int = _PAPER.normal_neighbors,
                 huber: float = _PAPER.huber, anderson: int = _PAPER.anderson,
                 gicp_neighbors: int = _PAPER.gicp_neighbors, device: Optional[str] = None,
                 search: Optional[str] = None, threads: Optional[int] = None, kernel_dir: Optional[str] = None):
        self._icp = _fpps.IterativeClosestPoint(
            backend, _settings(max_correspondence_distance, max_iterations, transformation_epsilon, method,
                               normal_radius, huber, anderson, normal_neighbors, gicp_neighbors),
            _backend_options(device, search, threads, kernel_dir))

    @property
    def backend(self) -> str:
        """The backend's name."""
        return self._icp.backend

    @property
    def description(self) -> str:
        """What runs: device, grid, caches of the latest call."""
        return self._icp.description

    def set_target(self, target) -> None:
        """Sets (and keeps) the target cloud; its grid or tree is built at the next align."""
        self._icp.set_target(target)

    def align(self, source, init=None) -> Result:
        """Aligns `source` onto the target, from `init` (4 x 4, default identity). Releases the GIL."""
        return self._icp.align(source, init)


def align(source, target, *, max_correspondence_distance: float = _PAPER.max_correspondence_distance,
          max_iterations: int = _PAPER.max_iterations, transformation_epsilon: float = _PAPER.transformation_epsilon,
          method: str = _PAPER.method, backend: Optional[str] = None,
          init=None, normal_radius: float = _PAPER.normal_radius, normal_neighbors: int = _PAPER.normal_neighbors,
          huber: float = _PAPER.huber, anderson: int = _PAPER.anderson, gicp_neighbors: int = _PAPER.gicp_neighbors,
          device: Optional[str] = None, search: Optional[str] = None, threads: Optional[int] = None) -> Result:
    """Registers `source` onto `target` and returns a Result.

    Result: transformation (4 x 4 float64), converged (PCL's meaning), iterations,
    stop_reason ("transformation", "absolute_mse", "relative_mse", "max_iterations",
    "not_enough_correspondences", "degenerate"), fitness (PCL's getFitnessScore: a nearest-neighbour pass
    without a distance limit, computed when first read, before the next align on the same object), rmse
    (of the inliers within the max distance), time_ms (the align call, target preparation included).
    Raises ValueError for bad shapes, dtypes, empty or all-NaN clouds and invalid
    settings; RuntimeError for a missing OpenCL device or a failed kernel build.
    """
    icp = IterativeClosestPoint(backend, max_correspondence_distance=max_correspondence_distance,
                                max_iterations=max_iterations, transformation_epsilon=transformation_epsilon,
                                method=method, normal_radius=normal_radius, normal_neighbors=normal_neighbors,
                                huber=huber, anderson=anderson, gicp_neighbors=gicp_neighbors,
                                device=device, search=search, threads=threads)
    icp.set_target(target)
    return icp.align(source, init)


class Odometry:
    """LiDAR odometry, one scan at a time: register(points) returns the scan's pose (world <- sensor).

    Defaults are the measured best of `fpps odometry`: point-to-plane,
    constant-velocity prediction, a local map (a voxel map of the previous
    scans, which enter it thinned to one point per map_voxel; 0.3 m voxels of
    up to 3 points within 100 m; map="frame": the previous scan), 4096
    sampled source points (spread over 1 m voxels first with the local map;
    source_voxel sets it), 1.0 m. with_last_scan=True adds the previous scan,
    whole, to the map's points. Unset map settings take the C++ defaults.
    """

    def __init__(self, backend: Optional[str] = None, *, method: str = _ODOMETRY.method,
                 max_correspondence_distance: float = _ODOMETRY.max_correspondence_distance,
                 max_iterations: int = _ODOMETRY.max_iterations,
                 transformation_epsilon: float = _ODOMETRY.transformation_epsilon,
                 normal_radius: float = _ODOMETRY.normal_radius, normal_neighbors: int = _ODOMETRY.normal_neighbors,
                 huber: float = _ODOMETRY.huber,
                 sample: int = _ODOMETRY_OPTIONS.sample, constant_velocity: bool = True, deskew: bool = False,
                 map: str = "local",
                 voxel_size: Optional[float] = None, points_per_voxel: Optional[int] = None,
                 map_radius: Optional[float] = None, map_voxel: Optional[float] = None,
                 source_voxel: Optional[float] = None, with_last_scan: bool = False,
                 adaptive_threshold: bool = False, device: Optional[str] = None, threads: Optional[int] = None):
        if map not in ("frame", "local"):
            raise ValueError(f"fpps: map must be 'frame' or 'local', got {map!r}")
        if int(sample) < 0:
            raise ValueError("fpps: sample must be >= 0 (0: all points)")
        o = _fpps.OdometryOptions()
        o.sample = int(sample)
        if source_voxel is not None:
            if float(source_voxel) < 0:
                raise ValueError("fpps: source_voxel must be >= 0")
            o.source_voxel = float(source_voxel)
        o.constant_velocity = bool(constant_velocity)
        o.deskew = bool(deskew)
        o.local_map = map == "local"
        m = _fpps.LocalMapOptions()  # None: the C++ defaults, as `fpps odometry` has them
        _set_given(m, float, voxel_size=voxel_size, radius=map_radius)
        _set_given(m, int, points_per_voxel=points_per_voxel)
        o.map = m
        if map_voxel is not None:
            o.map_voxel = float(map_voxel)
        o.adaptive_threshold = bool(adaptive_threshold)
        o.with_last_scan = bool(with_last_scan)
        self._odometry = _fpps.Odometry(
            backend, _settings(max_correspondence_distance, max_iterations, transformation_epsilon, method,
                               normal_radius, huber, normal_neighbors=normal_neighbors,
                               base=_fpps.Settings.odometry),
            _backend_options(device, None, threads), o)

    def register(self, points, prior=None, times=None, stamp=None):
        """Registers the next scan ((N, 3) or (N, 4) array) and returns its 4 x 4 pose. Releases the GIL.

        A scan that cannot be registered (too few or degenerate correspondences) is posed by the
        prediction and listed in `unregistered`; the run goes on.
        prior: the motion since the previous scan from another source (IMU, wheels, GNSS; 4 x 4, mapping this
        scan's points into the previous scan's frame) as the prediction in place of constant velocity.
        times: each point's capture time (s, any origin), for deskew=True; without them it goes by azimuth.
        stamp: the scan's time (s, any origin): constant velocity then goes by time (keyframes at
        irregular times), as `fpps odometry` does with times.txt or a recording's stamps.
        """
        return self._odometry.register(points, None if times is None else np.asarray(times, np.float32), prior,
                                       None if stamp is None else float(stamp))

    @property
    def unregistered(self) -> List[int]:
        """The frames that could not be registered (posed by the prediction, kept out of the map)."""
        return self._odometry.unregistered

    @property
    def poses(self):
        """All poses so far, an (N, 4, 4) float64 array (the first is the identity)."""
        return self._odometry.poses

    @property
    def latencies_ms(self) -> List[float]:
        """Milliseconds each registered frame took (all but the first scan)."""
        return self._odometry.latencies_ms


class Localizer:
    """Localization in a prior map: localize(points) registers each scan against the map (prepared once).

    map: the map's points ((N, 3) or (N, 4) array), or the path of what `fpps map` wrote: a map
    file (read whole) or a tile directory (`--tile-size`: only the tiles within tile_range m of the
    vehicle are read and prepared, loaded ahead along the motion and dropped behind);
    initial: the first scan's pose in the map (4 x 4, map <- sensor), a guess. Point-to-plane,
    1.0 m, constant-velocity prediction. localize returns a dict: lost (the scan did not land: too
    few of its points near the map or too large an RMSE; pose is then the prediction), recovered
    (found by the search around the last good pose), pose, inlier_share, rmse, iterations,
    latency_ms, map_points (the target's: resident tiles' for a tile directory), tiles_ms,
    covariance (6 x 6 in the map's frame, as Result.covariance; None for a lost frame).
    Releases the GIL while it registers.
    """

    def __init__(self, map, initial, backend: Optional[str] = None, *, method: str = _ODOMETRY.method,
                 max_correspondence_distance: float = _ODOMETRY.max_correspondence_distance,
                 max_iterations: int = _ODOMETRY.max_iterations,
                 transformation_epsilon: float = _ODOMETRY.transformation_epsilon,
                 normal_radius: float = _ODOMETRY.normal_radius, normal_neighbors: int = _ODOMETRY.normal_neighbors,
                 min_inlier_share: Optional[float] = None, max_rmse: Optional[float] = None,
                 sample: Optional[int] = None, tile_range: Optional[float] = None,
                 device: Optional[str] = None, threads: Optional[int] = None):
        o = _fpps.LocalizerOptions()  # None: the C++ defaults, as `fpps localize` has them
        _set_given(o, float, min_inlier_share=min_inlier_share, max_rmse=max_rmse, tile_range=tile_range)
        if isinstance(map, (str, os.PathLike)):  # what `fpps map` wrote: a tile directory, or a map file
            map = str(map) if os.path.isdir(map) else read_cloud(map)
        if sample is not None:
            if int(sample) < 0:
                raise ValueError("fpps: sample must be >= 0 (0: all points)")
            o.sample = int(sample)
        self._localizer = _fpps.Localizer(
            map, initial, backend,
            _settings(max_correspondence_distance, max_iterations, transformation_epsilon, method, normal_radius,
                      _ODOMETRY.huber, normal_neighbors=normal_neighbors, base=_fpps.Settings.odometry),
            _backend_options(device, None, threads), o)

    def localize(self, points, prior=None) -> dict:
        """Registers the next scan against the map; prior: the motion since the previous scan (4 x 4)."""
        return self._localizer.localize(points, prior)

    @property
    def map_points(self) -> int:
        """Points in the map (a tile directory: in its resident tiles)."""
        return self._localizer.map_points

    @property
    def tile_loads(self) -> int:
        """Tiles read so far (0 for a map given whole)."""
        return self._localizer.tile_loads

    @property
    def tile_drops(self) -> int:
        """Tiles dropped so far, behind the vehicle."""
        return self._localizer.tile_drops


def read_cloud(path: str):
    """Reads a KITTI .bin, PCD or PLY file into an (N, 3) float32 array. Raises fpps.IoError (an OSError)."""
    return _fpps.read_cloud(str(path))


def random_sample(points, n: int, seed: int = 1):
    """n of the finite points, chosen by fpps's seeded sampler (as `fpps align --sample n --seed seed`)."""
    if int(n) < 0 or int(seed) < 0:
        raise ValueError("fpps: n and seed must be >= 0")
    return _fpps.random_sample(points, int(n), int(seed))


def evaluate(poses, ground_truth) -> dict:
    """KITTI's odometry metric and the ATE of (N, 4, 4) poses against ground truth (same frame).

    translation_percent and rotation_deg_per_m are None when the path is too
    short for any subsequence (segments == 0).
    """
    return _fpps.evaluate(poses, ground_truth)


def to_camera_poses(velodyne_poses, velo_to_cam, first):
    """Velodyne-frame poses to KITTI camera poses Tr V Tr^-1, anchored at `first`."""
    return _fpps.to_camera_poses(velodyne_poses, velo_to_cam, first)
