"""Type stubs of rlnn's native module (crates/rlnn-py), checked against it by mypy.stubtest."""

import os
import pathlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "RlnnError",
    "ParseError",
    "MapError",
    "ConfigError",
    "ArgumentError",
    "FileFormatError",
    "FileError",
    "MissingFileError",
    "DivergedError",
    "Env",
    "VecEnv",
    "Swarm",
    "Map",
    "QNetwork",
    "QTable",
    "FrameRenderer",
    "write_gif",
    "load_map",
    "builtin_maps",
    "generate_map",
    "evaluate",
    "compare",
    "compare_seeds",
    "check_action",
    "train",
    "resume",
    "resolve_config",
    "load_run",
    "expand_sweep",
    "sweep_notices",
    "sweep_local",
    "run_trial",
    "write_sweep_table",
    "mark_trial_stopped",
    "trial_status",
    "SWEEP_OPTIONS",
    "SWEEP_COLUMNS",
    "TABLE_METRICS",
    "TUNE_METRICS",
    "LANES_REMOVED",
    "MAX_SEEDS",
    "_panic_for_test",
    "_panic_detached_for_test",
]

__version__: str

_Path = str | os.PathLike[str]
_MapLike = str | os.PathLike[str] | Map
_ConfigLike = Mapping[str, Any] | str | os.PathLike[str] | None
_SpecLike = Mapping[str, Any] | str | os.PathLike[str]
_F32 = npt.NDArray[np.float32]
_Pose = tuple[float, float, float]

class RlnnError(Exception):
    """Base class of every error raised by rlnn."""

class ParseError(RlnnError, ValueError):
    """A map or config is not valid TOML, or a file or dict does not match the schema."""

class MapError(RlnnError, ValueError):
    """A map describes an impossible world, or names no built-in map."""

class ConfigError(RlnnError, ValueError):
    """A configuration value is out of its valid range, or a sweep spec is invalid; the message names the key."""

class ArgumentError(RlnnError, ValueError):
    """An argument is invalid: an action out of range, an array of the wrong dtype, shape or layout."""

class FileFormatError(RlnnError, ValueError):
    """A model, checkpoint or run folder is unreadable, corrupted, or does not fit."""

class FileError(RlnnError, OSError):
    """A file or folder could not be read or written."""

class MissingFileError(FileError, FileNotFoundError):
    """A file or folder does not exist."""

class DivergedError(RlnnError):
    """Training produced non-finite weights or Q-values."""

@final
class Map:
    """A validated map: a walled arena, the robot's start pose and the obstacles."""

    @staticmethod
    def builtin(name: str) -> Map: ...
    @staticmethod
    def load(path: _Path) -> Map: ...
    @staticmethod
    def from_toml(text: str, source_name: str = "<string>") -> Map: ...
    @staticmethod
    def from_dict(data: Mapping[str, Any]) -> Map: ...
    @property
    def name(self) -> str: ...
    @property
    def width(self) -> float: ...
    @property
    def height(self) -> float: ...
    @property
    def wall_thickness(self) -> float: ...
    @property
    def start(self) -> _Pose: ...
    @property
    def obstacles(self) -> list[dict[str, Any]]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_toml(self) -> str: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class Env:
    """One robot in one world: the paper's MDP with numpy observations."""

    def __new__(cls, map: _MapLike | None = None, config: _ConfigLike = None, seed: int | None = None) -> Env: ...
    def reset(self, seed: int | None = None) -> _F32: ...
    def step(self, action: int | np.integer[Any]) -> tuple[_F32, float, bool, dict[str, Any]]: ...
    @property
    def observation(self) -> _F32: ...
    @property
    def pose(self) -> _Pose: ...
    @property
    def start(self) -> _Pose: ...
    @property
    def steps(self) -> int: ...
    @property
    def observation_size(self) -> int: ...
    @property
    def num_actions(self) -> int: ...
    @property
    def robot_radius(self) -> float: ...
    @property
    def config(self) -> dict[str, Any]: ...
    @property
    def map(self) -> Map: ...
    def sensor_distances(self) -> _F32: ...
    def set_pose(self, x: float, y: float, theta: float) -> bool: ...
    def robot_fits(self, x: float, y: float, theta: float = 0.0) -> bool: ...
    @property
    def mover_indices(self) -> list[int]: ...
    def mover_positions(self) -> _F32: ...
    @property
    def mover_origins(self) -> _F32: ...
    @staticmethod
    def action_names() -> list[str]: ...

@final
class Swarm:
    """Several robots in one world, stepped together in one call with the GIL released."""

    def __new__(cls, map: _MapLike | None = None, robots: int | None = None, config: _ConfigLike = None, seed: int | None = None) -> Swarm: ...
    def reset(self, seed: int | None = None) -> _F32: ...
    def step(self, actions: npt.ArrayLike) -> tuple[_F32, _F32, npt.NDArray[np.bool_], dict[str, Any]]: ...
    @property
    def robots(self) -> int: ...
    @property
    def observation(self) -> _F32: ...
    @property
    def pose(self) -> _F32: ...
    @property
    def starts(self) -> _F32: ...
    @property
    def steps(self) -> int: ...
    @property
    def observation_size(self) -> int: ...
    @property
    def num_actions(self) -> int: ...
    @property
    def robot_radius(self) -> float: ...
    @property
    def config(self) -> dict[str, Any]: ...
    @property
    def map(self) -> Map: ...
    def sensor_distances(self, k: int) -> _F32: ...
    def set_pose(self, k: int, x: float, y: float, theta: float) -> bool: ...
    @property
    def mover_indices(self) -> list[int]: ...
    def mover_positions(self) -> _F32: ...
    @property
    def mover_origins(self) -> _F32: ...

@final
class VecEnv:
    """n worlds stepped in one call, spread over cores with the GIL released."""

    def __new__(cls, n: int, map: _MapLike | None = None, config: _ConfigLike = None, seed: int | None = None) -> VecEnv: ...
    @property
    def num_envs(self) -> int: ...
    def __len__(self) -> int: ...
    @property
    def observation_size(self) -> int: ...
    @property
    def num_actions(self) -> int: ...
    def reset(
        self, seed: int | Sequence[int] | None = None, mask: npt.NDArray[np.bool_] | None = None
    ) -> _F32: ...
    def step(
        self, actions: npt.NDArray[np.int64] | npt.NDArray[np.int32], reset: npt.NDArray[np.bool_] | None = None
    ) -> tuple[_F32, _F32, npt.NDArray[np.bool_], dict[str, Any]]: ...
    @property
    def observations(self) -> _F32: ...
    @property
    def poses(self) -> _F32: ...
    @property
    def steps(self) -> npt.NDArray[np.uint64]: ...
    @property
    def config(self) -> dict[str, Any]: ...
    @property
    def map(self) -> Map: ...
    def sensor_distances(self, index: int) -> _F32: ...
    def mover_positions(self, index: int) -> _F32: ...
    @property
    def mover_origins(self) -> _F32: ...

@final
class QNetwork:
    """The RLNN's Q-network: Q(x) = w2 @ sigmoid(w1 @ x + b1) + b2."""

    def __new__(cls, w1: _F32, b1: _F32, w2: _F32, b2: _F32) -> QNetwork: ...
    @staticmethod
    def load(path: _Path) -> QNetwork: ...
    def predict(self, obs: _F32) -> _F32: ...
    def act(self, obs: _F32) -> Any: ...
    def save(self, path: _Path) -> None: ...
    def to_onnx(self, path: _Path) -> None: ...
    @property
    def shape(self) -> tuple[int, int, int]: ...
    @property
    def w1(self) -> _F32: ...
    @property
    def b1(self) -> _F32: ...
    @property
    def w2(self) -> _F32: ...
    @property
    def b2(self) -> _F32: ...

@final
class QTable:
    """The tabular baseline's Q-table."""

    @staticmethod
    def load(path: _Path) -> QTable: ...
    def predict(self, obs: _F32) -> _F32: ...
    def act(self, obs: _F32) -> Any: ...
    def to_onnx(self, path: _Path) -> None: ...
    def state_index(self, obs: _F32) -> int: ...
    @property
    def q_table(self) -> _F32: ...
    @property
    def bin_edges(self) -> _F32: ...
    @property
    def inputs(self) -> int: ...

@final
class FrameRenderer:
    """Frames of one map drawn by the core: the arena, obstacles, robots, rays and trails."""

    def __new__(
        cls,
        map: _MapLike,
        robot_radius: float,
        sensor_angles_deg: Sequence[float],
        sensor_range: float,
        width: int = 480,
    ) -> FrameRenderer: ...
    def draw(
        self,
        poses: Sequence[Sequence[float]] | npt.ArrayLike,
        distances: Sequence[Sequence[float]] | Sequence[_F32],
        trails: Sequence[Sequence[Sequence[float]]] = ...,
        mover_offsets: npt.ArrayLike | None = None,
    ) -> npt.NDArray[np.uint8]: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...

def write_gif(path: _Path, frames: Sequence[npt.NDArray[np.uint8]], fps: float = 15.0) -> pathlib.Path: ...
def load_map(map: _MapLike, *, start: Sequence[float] | None = None) -> Map: ...
def builtin_maps() -> list[str]: ...
def generate_map(
    seed: int,
    *,
    obstacles: int = 12,
    width: float = 8.0,
    height: float = 8.0,
    min_gap: float = 0.7,
    min_size: float = 0.2,
    max_size: float = 0.6,
) -> Map: ...
def evaluate(run_dir: _Path, *, map: _MapLike | None = None, steps: int = 1000, seed: int = 0) -> dict[str, Any]: ...
def compare_seeds(count: int | np.integer[Any]) -> list[int]: ...
def check_action(action: object, what: str) -> int: ...
def compare(
    config: Mapping[str, Any],
    out: _Path,
    *,
    algos: Sequence[str],
    seeds: Sequence[int],
    overwrite: bool = False,
    workers: int | None = None,
    callback: Callable[[dict[str, Any]], object] | None = None,
) -> dict[str, Any]: ...
def train(
    config: _ConfigLike = None,
    *,
    out: _Path | None = None,
    overwrite: bool = False,
    callback: Callable[[dict[str, Any]], object] | None = None,
    tensorboard: _Path | None = None,
) -> dict[str, Any]: ...
def resume(
    dir: _Path, *, callback: Callable[[dict[str, Any]], object] | None = None, tensorboard: _Path | None = None
) -> dict[str, Any]: ...
def load_run(dir: _Path) -> dict[str, Any]: ...
def resolve_config(
    config: _ConfigLike = None,
    *,
    map: _Path | None = None,
    algo: str | None = None,
    epochs: int | None = None,
    steps_per_epoch: int | None = None,
    seed: int | None = None,
    checkpoint_every: int | None = None,
    robots: int | None = None,
    learners: str | None = None,
    start: Sequence[float] | None = None,
) -> dict[str, Any]: ...
def expand_sweep(spec: _SpecLike, out: _Path | None = None) -> list[dict[str, Any]]: ...
def sweep_notices(spec: _SpecLike) -> list[str]: ...
def sweep_local(
    spec: _SpecLike,
    out: _Path,
    *,
    workers: int | None = None,
    max_trials: int | None = None,
    callback: Callable[[dict[str, Any]], object] | None = None,
    tensorboard: _Path | None = None,
) -> dict[str, Any]: ...
def run_trial(
    trial: dict[str, Any],
    out: _Path,
    *,
    callback: Callable[[dict[str, Any]], object] | None = None,
    stop_reason: str | None = None,
    tensorboard: _Path | None = None,
) -> dict[str, Any]: ...
def write_sweep_table(spec: _SpecLike, out: _Path) -> str: ...
def mark_trial_stopped(trial: dict[str, Any], out: _Path, epoch: int, reason: str) -> bool: ...
def trial_status(trial: dict[str, Any], out: _Path) -> str | None: ...

SWEEP_OPTIONS: list[dict[str, Any]]
SWEEP_COLUMNS: list[str]
TABLE_METRICS: list[str]
TUNE_METRICS: list[str]
LANES_REMOVED: str
MAX_SEEDS: int

def _panic_for_test(message: str) -> None: ...
def _panic_detached_for_test(message: str) -> None: ...
