# Type stubs of fpps's compiled core (the public API, with docstrings, is fpps/__init__.py).
from typing import Any, Dict, List, Optional, Union

import numpy as np
import numpy.typing as npt

class IoError(OSError): ...

class Settings:
    max_correspondence_distance: float
    max_iterations: int
    transformation_epsilon: float
    method: str
    normal_radius: float
    normal_neighbors: int
    huber: float
    anderson: int
    def __init__(self) -> None: ...  # the paper's protocol
    @staticmethod
    def odometry() -> "Settings": ...  # odometry's and localization's: point-to-plane

METHODS: List[str]

class BackendOptions:
    device: str
    search: str
    variant: str
    threads: int
    binary: str
    kernel_dir: str
    work_group_size: int
    def __init__(self) -> None: ...

class LocalMapOptions:
    voxel_size: float
    points_per_voxel: int
    radius: float
    def __init__(self) -> None: ...

class OdometryOptions:
    sample: int
    source_voxel: float
    constant_velocity: bool
    deskew: bool
    local_map: bool
    map: LocalMapOptions
    map_voxel: float
    with_last_scan: bool
    adaptive_threshold: bool
    def __init__(self) -> None: ...

class Result:
    @property
    def transformation(self) -> npt.NDArray[np.float64]: ...
    converged: bool
    iterations: int
    stop_reason: str
    fitness: float
    rmse: float
    time_ms: float
    @property
    def covariance(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def weakest_translation(self) -> Optional[npt.NDArray[np.float64]]: ...

class IterativeClosestPoint:
    def __init__(self, backend: Optional[str], settings: Settings, options: BackendOptions) -> None: ...
    def set_target(self, target: npt.ArrayLike) -> None: ...
    def align(self, source: npt.ArrayLike, init: Optional[npt.ArrayLike] = None) -> Result: ...
    @property
    def backend(self) -> str: ...
    @property
    def description(self) -> str: ...

class Odometry:
    def __init__(self, backend: Optional[str], settings: Settings, options: BackendOptions,
                 odometry: OdometryOptions) -> None: ...
    def register(self, points: npt.ArrayLike, times: Optional[npt.ArrayLike] = None,
                 prior: Optional[npt.ArrayLike] = None,
                 stamp: Optional[float] = None) -> npt.NDArray[np.float64]: ...
    @property
    def unregistered(self) -> List[int]: ...
    @property
    def poses(self) -> npt.NDArray[np.float64]: ...
    @property
    def latencies_ms(self) -> List[float]: ...
    @property
    def map_points(self) -> int: ...

class LocalizerOptions:
    sample: int
    source_voxel: float
    constant_velocity: bool
    min_inlier_share: float
    max_rmse: float
    tile_range: float
    lookahead_frames: float
    def __init__(self) -> None: ...

class Localizer:
    def __init__(self, map: Union[npt.ArrayLike, str], initial: npt.ArrayLike, backend: Optional[str], settings: Settings,
                 options: BackendOptions, localizer: LocalizerOptions) -> None: ...
    def localize(self, points: npt.ArrayLike, prior: Optional[npt.ArrayLike] = None) -> Dict[str, Any]: ...
    @property
    def map_points(self) -> int: ...
    @property
    def tile_loads(self) -> int: ...
    @property
    def tile_drops(self) -> int: ...

class Sequence:
    name: str
    scans: List[str]
    times: List[float]
    ground_truth_warning: str
    @property
    def velo_to_cam(self) -> npt.NDArray[np.float64]: ...
    @property
    def ground_truth(self) -> Optional[npt.NDArray[np.float64]]: ...

def read_cloud(path: str) -> npt.NDArray[np.float32]: ...
def read_sequence(dir: str, velodyne_poses: bool = False) -> Sequence: ...
def find_sequences(dir: str) -> List[str]: ...
def to_camera_poses(velodyne: npt.ArrayLike, velo_to_cam: npt.ArrayLike,
                    first: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
def evaluate(estimate: npt.ArrayLike, ground_truth: npt.ArrayLike) -> dict: ...
def random_sample(points: npt.ArrayLike, n: int, seed: int) -> npt.NDArray[np.float32]: ...
def _numpy_conversions() -> int: ...
def backends() -> List[str]: ...
def default_backend() -> str: ...
def devices() -> str: ...
