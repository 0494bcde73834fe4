"""rlnn: a Q-learning robot that learns to avoid obstacles, as in "Reinforcement learning neural
network to the problem of autonomous mobile robot obstacle avoidance".

The world (a rapier2d scene), the IR sensors, the networks and the training loop are Rust
(``rlnn._rlnn``); this package adds a Gymnasium env, a native vector env and ``rlnn.train``.

- :class:`Env`, :class:`VecEnv`: the step API, numpy in and out; :class:`Swarm`: several
  robots in one world (the PettingZoo env ``rlnn.envs.MultiRobotEnv`` is built on it).
- :func:`train`, :func:`resume`, :class:`Run`: training runs, as ``rlnn train`` on the CLI.
- :class:`QNetwork`, :class:`QTable`: trained models from safetensors files.
- :class:`Map`, :func:`load_map`, :func:`builtin_maps`, :func:`generate_map`: maps;
  :func:`nav_suite`: the navigation suite's rooms (``nav-000`` on), with tiers and split.
- :func:`evaluate`: a trained run's greedy policy on any map; :func:`evaluate_episodes` and
  :func:`evaluate_policy`: a trained run's or any policy's episodes of a goal task; :func:`export_onnx`: its
  network as ONNX, with the policy card a robot's runtime feeds it by.
- :class:`FrameRenderer`, :func:`write_gif`: frames of a world as numpy arrays (drawn in Rust),
  and GIFs of them.
- :func:`sweep`, :func:`expand_sweep`, :func:`plot_sweep`: sweeps of parameters, maps and seeds,
  on this machine or on Ray (docs/SWEEPS.md); :func:`compare`: both learners over seeds.
- :mod:`rlnn.envs`: ``ObstacleAvoidanceEnv`` and ``ObstacleAvoidanceVectorEnv``, registered on
  import as ``"rlnn/ObstacleAvoidance-v0"`` for ``gymnasium.make`` and ``gymnasium.make_vec``.

Errors derive from :class:`RlnnError`; bad values are also ``ValueError``, missing files
``FileNotFoundError``.
"""

from rlnn._rlnn import (
    ArgumentError,
    ConfigError,
    DivergedError,
    Env,
    FileError,
    FileFormatError,
    FrameRenderer,
    Map,
    MapError,
    MissingFileError,
    ParseError,
    QNetwork,
    QTable,
    RlnnError,
    Swarm,
    VecEnv,
    __version__,
    builtin_maps,
    evaluate,
    evaluate_episodes,
    export_onnx,
    generate_map,
    load_map,
    nav_suite,
    resolve_config,
    write_gif,
)
from rlnn import envs
from rlnn.evaluation import evaluate_policy
from rlnn.sweeps import SweepResult, compare, expand_sweep, plot_sweep, sweep
from rlnn.training import Run, Trajectory, resume, train

envs.register_envs()

__all__ = [
    "ArgumentError",
    "ConfigError",
    "DivergedError",
    "Env",
    "FileError",
    "FileFormatError",
    "FrameRenderer",
    "Map",
    "MapError",
    "MissingFileError",
    "ParseError",
    "QNetwork",
    "QTable",
    "RlnnError",
    "Run",
    "SweepResult",
    "Trajectory",
    "Swarm",
    "VecEnv",
    "__version__",
    "builtin_maps",
    "compare",
    "envs",
    "evaluate",
    "evaluate_episodes",
    "evaluate_policy",
    "expand_sweep",
    "export_onnx",
    "generate_map",
    "load_map",
    "nav_suite",
    "plot_sweep",
    "resolve_config",
    "resume",
    "sweep",
    "train",
    "write_gif",
]
