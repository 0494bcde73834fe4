"""Training runs from Python: :func:`train` and :func:`resume` run the same core code as
``rlnn train`` (bit-identical metrics for the same config and seed) with the GIL released, and
return a :class:`Run`.

Ctrl-C stops a run at the next epoch boundary: the run folder (if ``out`` was given) then holds
a checkpoint of the last finished epoch, which :func:`resume` continues from, and
``KeyboardInterrupt`` is raised.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Union

import numpy as np
import numpy.typing as npt

from rlnn import _rlnn
from rlnn._rlnn import QNetwork, QTable

if TYPE_CHECKING:
    import pandas  # type: ignore[import-untyped, unused-ignore]

__all__ = ["Run", "Trajectory", "train", "resume"]

#: What ``train``'s ``config`` takes: None (the defaults), a dict of the TOML schema, or a path.
ConfigLike = Union[None, Mapping[str, Any], str, "os.PathLike[str]"]
#: A progress callback: called after every epoch with that epoch's metrics as a dict.
ProgressCallback = Callable[[dict[str, Any]], object]

@dataclass(frozen=True)
class Trajectory:
    """Recorded poses of one epoch (paper Figure 7).

    ``kind`` is ``"longest"`` (the epoch's longest collision-free stretch, ending with the
    collision that ended it) or ``"full"`` (every pose). Points are in time order: ``step`` is the
    step of the epoch (0 for the pose it began in), ``collision`` marks where a move hit
    something (the robot then went back to its start).
    """

    epoch: int
    kind: str
    step: npt.NDArray[np.int64]
    x: npt.NDArray[np.float32]
    y: npt.NDArray[np.float32]
    theta: npt.NDArray[np.float32]
    collision: npt.NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.step)


@dataclass
class Run:
    """A finished training run.

    Attributes:
        config: The resolved config, as the run folder's ``config.toml`` holds it.
        metrics: One row per epoch as numpy columns, in ``metrics.csv``'s order: ``epoch``,
            ``collisions``, ``reward``, ``mean_td_loss``, ``temperature``, ``forward_share``,
            ``longest_free_steps``, ``coverage``, ``steps`` (counts int64, the rest float32: the
            core's own types). A run of several robots sums them over the robots and adds
            ``robot_collisions``, as its ``metrics.csv`` does. A goal task
            (``config["task"]["kind"] == "goal"``) adds its episode columns after those:
            ``episodes``, ``successes``, ``success_rate``, ``timeouts``, ``collision_ends``,
            ``mean_steps_to_goal``, ``spl``; under a curriculum (``task.curriculum = "tiers"``)
            ``tier`` comes last, the tier each epoch trained on (a str array: ``"easy"``,
            ``"medium"`` or ``"hard"``). A wander run has none of them.
        trajectories: The recorded trajectories (see ``config["trajectories"]``).
        model: The trained learner: a :class:`~rlnn.QNetwork` (``algo="rlnn"``) or a
            :class:`~rlnn.QTable` (``algo="tabular"``).
        summary: Means over the first 10 and last 50 epochs, wall time, steps per second (empty
            for a loaded run that did not finish).
        dir: The run folder, if the run wrote one.
        wall_seconds: Wall time of each epoch (apart from ``metrics``, which is deterministic).
        robots: A run of several robots: one row per robot per epoch as numpy columns, as its
            ``robots.csv`` holds them (``epoch``, ``robot``, ``collisions``,
            ``robot_collisions``, ``reward``, ...), and in a goal run each robot's own episode
            columns, named as in ``metrics``; None for one robot.
    """

    config: dict[str, Any]
    metrics: dict[str, npt.NDArray[Any]]
    trajectories: list[Trajectory]
    model: QNetwork | QTable
    summary: dict[str, Any] = field(default_factory=dict)
    dir: Path | None = None
    wall_seconds: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    robots: dict[str, npt.NDArray[Any]] | None = None

    @property
    def epochs(self) -> int:
        """Number of epochs trained."""
        return len(self.metrics["epoch"])

    def to_pandas(self) -> pandas.DataFrame:
        """The metrics as a ``pandas.DataFrame`` indexed by epoch (needs pandas: ``rlnn[pandas]``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Run.to_pandas needs pandas: pip install 'rlnn[pandas]'") from e
        return pd.DataFrame(self.metrics).set_index("epoch")

    @classmethod
    def load(cls, dir: str | os.PathLike[str]) -> Run:
        """Read a run folder written by ``rlnn train`` or :func:`train` (``out=...``)."""
        return _from_native(_rlnn.load_run(dir))

    def __repr__(self) -> str:
        algo = self.config.get("algo", "?")
        where = f", dir={str(self.dir)!r}" if self.dir else ""
        return f"Run(algo={algo!r}, seed={self.config.get('seed')}, epochs={self.epochs}{where})"


def _from_native(raw: _rlnn._RunParts) -> Run:
    return Run(
        config=raw["config"],
        metrics=raw["metrics"],
        trajectories=[Trajectory(**t) for t in raw["trajectories"]],
        model=raw["model"],
        summary=raw["summary"] if raw["summary"] is not None else {},
        dir=Path(raw["dir"]) if raw["dir"] is not None else None,
        wall_seconds=raw["wall_seconds"],
        robots=raw["robots"],
    )


class _Progress:
    """A one-line progress display on stderr: rewritten in place on a terminal, a line every
    tenth of the run otherwise."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.tty = sys.stderr.isatty()

    def __call__(self, report: dict[str, Any]) -> None:
        epoch, epochs = report["epoch"], report["epochs"]
        line = (
            f"{self.label}: epoch {epoch}/{epochs}  collisions {report['collisions']}  "
            f"reward {report['reward']:.2f}  coverage {100 * report['coverage']:.1f}%"
        )
        if self.tty:
            end = "\n" if epoch == epochs else ""
            print(f"\r{line}", end=end, file=sys.stderr, flush=True)
        elif epoch == epochs or epoch % max(1, epochs // 10) == 0:
            print(line, file=sys.stderr, flush=True)


def _callback(progress: bool | ProgressCallback, label: str) -> ProgressCallback | None:
    if callable(progress):
        return progress
    return _Progress(label) if progress else None


def train(
    config: ConfigLike = None,
    *,
    map: str | os.PathLike[str] | None = None,
    algo: Literal["rlnn", "tabular"] | None = None,
    epochs: int | None = None,
    steps_per_epoch: int | None = None,
    seed: int | None = None,
    checkpoint_every: int | None = None,
    robots: int | None = None,
    learners: Literal["shared", "independent"] | None = None,
    start: Sequence[float] | None = None,
    out: str | os.PathLike[str] | None = None,
    overwrite: bool = False,
    progress: bool | ProgressCallback = True,
    tensorboard: str | os.PathLike[str] | None = None,
) -> Run:
    """Train a learner, as ``rlnn train`` does, and return the :class:`Run`.

    Args:
        config: None (the defaults of ``rlnn config``), a dict of the experiment TOML's keys
            (missing keys take their defaults), or a path to an experiment TOML file.
        map: A built-in map name, a path to a map TOML file, or a path to a ROS map_server YAML
            beside its image (overrides ``config["map"]``).
        algo: ``"rlnn"`` (the network with replay) or ``"tabular"`` (overrides the config).
        epochs: Epochs to train (overrides the config; the paper's is 500).
        steps_per_epoch: Steps per epoch (overrides the config; the paper's is 1000).
        seed: Seed of every random stream of the run (overrides the config).
        checkpoint_every: Write the run folder every this many epochs (0: only at the end).
        robots: Robots in one world, each at its own ``[[starts]]`` pose of the map (overrides
            ``config["env"]["robots"]``; e.g. ``map="swarm"``, which has 8), or any number under
            a goal task whose starts are sampled (``task.start.sample``).
        learners: With several robots, ``"shared"`` (one learner fed by every robot, the
            default) or ``"independent"`` (one per robot); overrides ``config["learners"]``.
        start: The robot's start ``(x, y)`` or ``(x, y, theta)`` in place of the map's (a YAML
            map's default is the centre of its most open free cell); overrides
            ``config["start"]``.
        out: A run folder to write (``config.toml``, ``metrics.csv``, ``model.safetensors``,
            ``checkpoint.bin``, ...); None keeps everything in memory.
        overwrite: Replace an earlier run in ``out`` (otherwise that raises ``ArgumentError``).
        progress: True prints a progress line to stderr, False prints nothing, a callable is
            called after every epoch with that epoch's metrics (plus ``epochs`` and
            ``wall_seconds``) as a dict; an exception it raises stops the run at that epoch
            boundary (after the checkpoint) and propagates.
        tensorboard: A folder to write a TensorBoard event file to: each epoch's collisions,
            reward, coverage, TD loss and temperature, tagged ``rlnn/...`` (as ``rlnn train
            --tensorboard DIR``). The run folder keeps it, so :func:`resume` writes there too.

    Raises:
        ConfigError, ParseError, MapError: the config or map is invalid.
        DivergedError: the network's weights became non-finite.
        KeyboardInterrupt: Ctrl-C; the run folder keeps the last finished epoch.
    """
    overrides: dict[str, Any] = dict(
        map=map, algo=algo, epochs=epochs, steps_per_epoch=steps_per_epoch, seed=seed,
        checkpoint_every=checkpoint_every, robots=robots, learners=learners, start=start,
    )
    # Resolved (read, overridden and validated) once, as the CLI does, then trained as resolved.
    resolved = _rlnn.resolve_config(config, **overrides)
    callback = _callback(progress, f"{resolved['algo']} seed {resolved['seed']}")
    raw = _rlnn.train(resolved, out=out, overwrite=overwrite, callback=callback, tensorboard=tensorboard)
    return _from_native(raw)


def resume(
    dir: str | os.PathLike[str],
    *,
    progress: bool | ProgressCallback = True,
    tensorboard: str | os.PathLike[str] | None = None,
) -> Run:
    """Continue the run in folder ``dir`` from its checkpoint to its configured epochs; the
    result is bit-identical to a run never interrupted. It reads the map the run trained on
    from any working folder (refusing one changed since), and writes events to ``tensorboard``,
    or when that is None to the folder :func:`train` was given, if any."""
    raw = _rlnn.resume(dir, callback=_callback(progress, f"resume {os.fspath(dir)}"), tensorboard=tensorboard)
    return _from_native(raw)
