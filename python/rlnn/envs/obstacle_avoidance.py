"""The obstacle-avoidance task of the paper as a ``gymnasium.Env``."""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal, SupportsFloat, Union

import gymnasium as gym
import numpy as np
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
import numpy.typing as npt
from gymnasium import spaces

from rlnn import _rlnn
from rlnn._rlnn import Env, Map, Swarm, VecEnv
from rlnn.envs.observation import observation_box

if TYPE_CHECKING:
    from rlnn.envs.rendering import Renderer

__all__ = ["MODES", "ObstacleAvoidanceEnv", "env_settings"]

#: The two ways an episode can go on after a collision (see the class docstring).
MODES = ("continuing", "episodic")
Mode = Literal["continuing", "episodic"]
MapLike = Union[str, "os.PathLike[str]", Map]
EnvConfigLike = Union[None, Mapping[str, Any], str, "os.PathLike[str]"]

#: Longest trail drawn by ``render``, in poses.
TRAIL_LENGTH = 2000
_NOISE_SEED_BOUND = 2**63


def env_table(config: EnvConfigLike) -> dict[str, Any]:
    """``config`` as a dict of the ``[env]`` table's keys: None (no keys), such a dict, or a path to
    an experiment TOML file, whose ``[env]`` is used."""
    if config is None:
        return {}
    if isinstance(config, Mapping):
        return dict(config)
    return dict(_rlnn.resolve_config(config)["env"])


def env_settings(config: EnvConfigLike, mode: str) -> dict[str, Any]:
    """The env settings dict for ``mode``: ``config``'s (:func:`env_table`) with ``on_collision``
    set by the mode."""
    if mode not in MODES:
        raise _rlnn.ArgumentError(f"mode must be one of {', '.join(map(repr, MODES))}, got {mode!r}")
    settings = env_table(config)
    settings["on_collision"] = "reset-to-start" if mode == "continuing" else "end-episode"
    return settings


def noise_seed(rng: np.random.Generator) -> int:
    """A seed for the core's sensor-noise RNG, drawn from a Gymnasium ``np_random``."""
    return int(rng.integers(0, _NOISE_SEED_BOUND))


def reset_core(env: Any, seed: int | None) -> npt.NDArray[np.float32]:
    """Reset a single Gymnasium env's core (``env.core``): Gymnasium's own reset with ``seed``,
    then a new noise seed from its ``np_random`` when a seed is given or on the first reset
    (otherwise the noise stream runs on). Returns the core's first observation."""
    gym.Env.reset(env, seed=seed)
    reseed = None
    if seed is not None or not env._seeded:
        reseed = noise_seed(env.np_random)
        env._seeded = True
    obs: npt.NDArray[np.float32] = env.core.reset(seed=reseed)
    return obs


def render_env(env: Any, goal: tuple[tuple[float, float], Any, float] | None) -> npt.NDArray[np.uint8] | None:
    """A single env's frame (``rgb_array``) or window (``human``): its core's world, pose, rays,
    trail and movers, and ``goal`` (the episode's start, goal and reach radius) if given."""
    if env.render_mode is None:
        gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
        return None
    if env._renderer is None:
        from rlnn.envs.rendering import Renderer

        env._renderer = Renderer.of(env.core, interactive=env.render_mode == "human")
    offsets = env.core.mover_positions() - env.core.mover_origins
    env._renderer.draw(env.core.pose, env.core.sensor_distances(), list(env._trail), offsets, goal)
    if env.render_mode == "rgb_array":
        frame: npt.NDArray[np.uint8] = env._renderer.rgb()
        return frame
    env._renderer.show(env.metadata["render_fps"])
    return None


def close_env(env: Any) -> None:
    """Close a single env's render window, if any; it takes no more steps or resets."""
    env._closed = True
    if env._renderer is not None:
        env._renderer.close()
        env._renderer = None


def action_space(core: Env | VecEnv | Swarm) -> spaces.Discrete | spaces.Box:
    """The Gymnasium space of a core env's actions: ``Discrete(n)`` of its discrete actions, or
    ``Box(-1, 1, (2,), float32)`` under ``env.actions.kind = "continuous"``."""
    if core.action_kind == "continuous":
        return spaces.Box(-1.0, 1.0, (2,), np.float32)
    return spaces.Discrete(core.num_actions)


class ObstacleAvoidanceEnv(gym.Env[npt.NDArray[np.float32], Any]):
    """A differential-drive robot with eight IR sensors learns to wander among obstacles.

    ## Description

    The task of "Reinforcement learning neural network to the problem of autonomous mobile robot
    obstacle avoidance": a round robot (0.5 m across) in a walled room with obstacles of mixed
    shapes chooses one of five motion patterns every control step, and is rewarded for moving
    forward and punished for hitting anything. The world is a rapier2d scene stepped in Rust
    (``rlnn.Env``); the sensors are ray casts.

    ## Action Space

    ``Discrete(5)``, in the paper's order (section 4.1, Figure 5b):

    | Num | Action         | Motion per step (defaults)        |
    |-----|----------------|-----------------------------------|
    | 0   | FORWARD        | 5 cm straight ahead               |
    | 1   | RIGHT FORWARD  | 3.75 cm while turning 4.1 deg right |
    | 2   | LEFT FORWARD   | 3.75 cm while turning 4.1 deg left  |
    | 3   | RIGHT ROTATION | turn 8.2 deg right in place       |
    | 4   | LEFT ROTATION  | turn 8.2 deg left in place        |

    ``config={"actions": {"list": [{"name": ..., "left": ..., "right": ...}, ...]}}`` replaces
    the five with named wheel-speed pairs (rad/s): the space is then ``Discrete(len(list))``.

    Under ``config={"actions": {"kind": "continuous", "mode": "wheels"}}`` the space is
    ``Box(-1, 1, (2,), float32)``: the two wheel speeds as shares of ``max_wheel_speed``
    (default 5 rad/s, the paper's FORWARD speed), or with ``"mode": "unicycle"`` the forward
    speed and the counter-clockwise turn rate (wheels ``(a0 - a1, a0 + a1) * max_wheel_speed``,
    scaled down together where a wheel would pass full speed). Values outside [-1, 1] are
    clipped, as Stable-Baselines3 expects of a ``Box(-1, 1)`` env; a NaN or infinite value
    raises ``rlnn.ArgumentError``.

    ## Observation Space

    ``Box(0, 1, (8,), float32)``: one reading per IR sensor, the distance from the body's surface
    to the nearest obstacle along the sensor's ray over the range (0.8 m); 1 means nothing in
    range, 0 an obstacle touching the body. Sensors face 90, 45, 12.5, -12.5, -45, -90 degrees
    from the heading (left to right) and -167.5, 167.5 (back). The settings (``config``) can
    change the sensors, their response curve and noise, or replace them with a 2D LiDAR
    (``{"sensors": {"kind": "lidar", "beams": 180, "fov_deg": 360.0, "range_m": 5.0}}``): then
    the space is ``Box(0, 1, (beams,), float32)``, each reading the distance from the robot's
    centre over ``range_m``. A sense of motion (``{"observation": {"history": 2, "deltas":
    True}}``) appends the readings of the steps before, newest first, then each reading's change
    since the last step (in [-1, 1], so the space's lower bound is -1 there); after a reset, and
    after a collision's return to the start, the older readings repeat the first and the changes
    are 0. ``{"observation": {"last_action": True}}`` ends the observation with the action taken
    last step, one entry per action (1 for the one taken; all 0 after a reset or a return to the
    start). ``core.observation_layout`` names every entry (``ir3``, ``ir3_prev1``, ``d_ir3``,
    ``last_forward``) with its source, sensor angle, unit and scale.

    ## Rewards

    Paper eq. 5: +0.02 for FORWARD, RIGHT FORWARD and LEFT FORWARD, -0.01 for RIGHT ROTATION and
    LEFT ROTATION, -1.00 for a move that would hit a wall or an obstacle (the move is refused).
    A listed pair is in the forward class if its forward speed ``(left + right) / 2`` is above
    zero, else in the rotation class, unless it gives its own ``reward``. A continuous move pays
    ``s * 0.02 + (1 - s) * -0.01``, ``s`` its forward speed as a share of full speed (floored
    at 0): full speed straight pays what FORWARD pays, a spin or a reverse what a rotation pays.

    ## Starting State

    The map's start pose (on the ``paper`` map: x = 1 m, y = 1 m, heading 0, facing +x). Sensor
    noise (off by default) is seeded from ``reset(seed=...)`` through ``self.np_random``;
    ``options={"pose": (x, y, theta)}`` starts elsewhere (raises if the body does not fit there).

    ## Episode End

    - ``mode="continuing"`` (the paper's, section 3.3 step 7): a collision sends the robot back to
      the start pose and the episode goes on; it never terminates. ``gymnasium.make`` truncates it
      after 1000 steps, one epoch of the paper (section 4.2).
    - ``mode="episodic"``: a collision terminates the episode (the robot stays where it was);
      also truncated after 1000 steps by ``gymnasium.make``.

    ``info`` holds ``collided`` (this step hit something), ``pose`` (float32 x, y, theta),
    ``steps`` (since the reset) and ``collisions`` (since the reset: the epoch's count); on a
    map with moving obstacles also ``mover_positions``, float32 ``(movers, 2)``: where each is
    (``core.mover_indices`` says which obstacle each row is). A reset puts the movers back where
    the map places them, and its seed reseeds their random walks.

    As under ``gymnasium.make``'s order checks, even when built directly: ``step`` before the
    first ``reset`` raises ``gymnasium.error.ResetNeeded``, and ``step`` or ``reset`` after
    ``close()`` raises ``gymnasium.error.ClosedEnvironmentError`` (``close`` itself may be
    called again). A discrete action must be an int in 0..4 (a Python or numpy integer): a float
    or a bool raises ``TypeError``, an int out of range ``rlnn.ArgumentError`` (a ``ValueError``).

    ## Arguments

    ```python
    import gymnasium as gym
    import rlnn
    env = gym.make("rlnn/ObstacleAvoidance-v0", map="paper", mode="continuing",
                   config=None, render_mode="rgb_array")
    ```

    - ``map``: a built-in map name (``rlnn.builtin_maps()``), a path to a map TOML file, a path
      to a ROS ``map_server`` YAML beside its image, or an ``rlnn.Map``.
    - ``mode``: ``"continuing"`` or ``"episodic"`` (above).
    - ``config``: None (the paper's robot and rewards), a dict of the experiment TOML's ``[env]``
      keys (``robot``, ``sensors``, ``actions``, ``reward``), or a path to an experiment TOML file. Its
      ``on_collision`` is replaced by the mode's.
    - ``render_mode``: None, ``"rgb_array"`` (frames of the map, robot, sensor rays and trail,
      drawn with matplotlib without a window) or ``"human"`` (the same in a matplotlib window).
    - ``start``: None (the map's start; a YAML's most open cell) or ``(x, y)`` / ``(x, y, theta)``
      in metres and radians, the robot's start in place of the map's (as ``rlnn.load_map``).

    ## Version History

    - v0: Initial version: the paper's task on rlnn's rapier2d world.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(
        self,
        map: MapLike = "paper",
        mode: Mode = "continuing",
        config: EnvConfigLike = None,
        render_mode: str | None = None,
        start: Sequence[float] | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _rlnn.ArgumentError(f"render_mode must be None, 'human' or 'rgb_array', got {render_mode!r}")
        if start is not None:
            map = _rlnn.load_map(map, start=start)
        self.mode = mode
        self.render_mode = render_mode
        self.core = Env(map, config=env_settings(config, mode))
        self._has_movers = bool(self.core.mover_indices)
        self.observation_space = observation_box(self.core)
        self.action_space = action_space(self.core)
        self._collisions = 0
        self._seeded = False
        self._reset_done = False
        self._closed = False
        self._trail: deque[tuple[float, float]] = deque(maxlen=TRAIL_LENGTH)
        self._renderer: Renderer | None = None

    def _info(self, collided: bool, pose: tuple[float, float, float], steps: int) -> dict[str, Any]:
        info = {
            "collided": collided,
            "pose": np.array(pose, dtype=np.float32),
            "steps": steps,
            "collisions": self._collisions,
        }
        if self._has_movers:
            info["mover_positions"] = self.core.mover_positions()
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        """Put the robot at its start pose (or ``options["pose"]``); a seed reseeds the noise."""
        if self._closed:
            raise ClosedEnvironmentError("reset() on a closed ObstacleAvoidanceEnv; make a new one")
        obs = reset_core(self, seed)
        if options and options.get("pose") is not None:
            x, y, theta = (float(v) for v in options["pose"])
            if not self.core.set_pose(x, y, theta):
                raise _rlnn.ArgumentError(f"options['pose'] = {(x, y, theta)}: the robot's body does not fit there")
            obs = self.core.observation
        self._collisions = 0
        self._reset_done = True
        pose = self.core.pose
        self._trail.clear()
        self._trail.append((pose[0], pose[1]))
        if self.render_mode == "human":
            self.render()
        return obs, self._info(False, pose, 0)

    def step(
        self, action: np.int64 | int | npt.NDArray[np.float32]
    ) -> tuple[npt.NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]:
        """Hold ``action`` for one control step (an index, or two floats under continuous)."""
        if self._closed:
            raise ClosedEnvironmentError("step() on a closed ObstacleAvoidanceEnv; make a new one")
        if not self._reset_done:
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        # The core checks the action: not int(action), which would take 1.7 as action 1.
        obs, reward, collided, core_info = self.core.step(action)
        self._collisions += collided
        pose = core_info["pose"]
        if collided and self.mode == "continuing":
            self._trail.append((float("nan"), float("nan")))  # break the line at the jump to start
        self._trail.append((pose[0], pose[1]))
        if self.render_mode == "human":
            self.render()
        return obs, reward, core_info["terminated"], False, self._info(collided, pose, core_info["steps"])

    def render(self) -> npt.NDArray[np.uint8] | None:
        """A frame (``rgb_array``: uint8 ``(height, width, 3)``), or draw the window (``human``)."""
        return render_env(self, None)

    def close(self) -> None:
        """Close the render window, if any; the env takes no more steps or resets."""
        close_env(self)
