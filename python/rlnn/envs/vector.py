"""A native ``gymnasium.vector.VectorEnv``: n robots stepped together in Rust (``rlnn.VecEnv``),
with no Python loop per world."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rlnn import _rlnn
from rlnn._rlnn import VecEnv
from rlnn.envs.observation import observation_box
from rlnn.envs.obstacle_avoidance import TRAIL_LENGTH, EnvConfigLike, MapLike, Mode, action_space, env_settings, noise_seed

if TYPE_CHECKING:
    from rlnn.envs.rendering import Goal, Renderer

__all__ = ["ObstacleAvoidanceVectorEnv"]



def every_world(mask: npt.NDArray[np.bool_], **fields: Any) -> dict[str, Any]:
    """Vector infos: each field's per-world array, with Gymnasium's ``_name`` mask beside it."""
    infos: dict[str, Any] = {}
    for name, value in fields.items():
        infos[name] = value
        infos[f"_{name}"] = mask
    return infos

class ObstacleAvoidanceVectorEnv(VectorEnv[npt.NDArray[np.float32], npt.NDArray[Any], npt.NDArray[Any]]):
    """``num_envs`` copies of :class:`~rlnn.envs.ObstacleAvoidanceEnv` stepped in one Rust call.

    The task, spaces, rewards, modes and ``info`` keys are those of the single env; observations
    are float32 ``(num_envs, 8)``, actions an int array ``(num_envs,)`` (``MultiDiscrete``), or
    under continuous actions a float array ``(num_envs, 2)`` (``Box(-1, 1, (num_envs, 2))``), and
    infos dicts of arrays, each key with its ``_key`` mask, as Gymnasium's vector envs give them.
    ``reset(seed=s)`` seeds world ``i`` as the single env's ``reset(seed=s + i)`` would, so this
    env gives the same trajectories as a ``SyncVectorEnv`` of single envs.

    Arguments:
        num_envs: Number of worlds.
        map, mode, config: As for the single env.
        max_episode_steps: Truncate each world's episode after this many steps (``make_vec``
            passes the registered 1000, one epoch of the paper); None never truncates.
        render_mode: None or ``"rgb_array"`` (a tuple of one frame per world, each with
            its robot's trail, as the single env draws it).
        autoreset_mode: Gymnasium's ``AutoresetMode``: ``NEXT_STEP`` (default: a world whose
            episode ended is reset by the next ``step``, which returns its first observation
            with reward 0), ``SAME_STEP`` (reset within the step that ended it; the last
            observation is in ``info["final_obs"]``) or ``DISABLED`` (reset with
            ``reset(options={"reset_mask": mask})``).
        start: None (the map's start) or ``(x, y[, theta])``, as for the single env.
    """

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "render_fps": 30,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        map: MapLike = "paper",
        mode: Mode = "continuing",
        config: EnvConfigLike = None,
        max_episode_steps: int | None = 1000,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        start: Sequence[float] | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _rlnn.ArgumentError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if start is not None:
            map = _rlnn.load_map(map, start=start)
        self.mode = mode
        self._setup(VecEnv(num_envs, map, config=env_settings(config, mode)), render_mode, max_episode_steps, autoreset_mode)

    def _setup(self, core: VecEnv, render_mode: str | None, max_episode_steps: int | None, autoreset_mode: AutoresetMode | str) -> None:
        """The spaces and per-world state around ``core``, for this env and the point-goal one."""
        num_envs = core.num_envs
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.max_episode_steps = max_episode_steps
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.core = core
        self.single_observation_space = observation_box(self.core)
        self.single_action_space = action_space(self.core)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)
        self._collisions = np.zeros(num_envs, dtype=np.int64)
        self._all = np.ones(num_envs, dtype=np.bool_)
        self._seeded = False
        self._renderer: Renderer | None = None
        # Each world's recent positions, kept only when frames are drawn.
        self._trails: list[deque[tuple[float, float]]] | None = (
            [deque(maxlen=TRAIL_LENGTH) for _ in range(num_envs)] if render_mode is not None else None
        )

    def _record_trails(self, poses: npt.NDArray[np.float32], restarted: npt.NDArray[np.bool_], collided: npt.NDArray[np.bool_]) -> None:
        """Extend each world's trail to its pose: a fresh trail where the world was reset, a break
        in the line where a collision sent it back to the start (continuing mode)."""
        if self._trails is None:
            return
        jumped = collided & ~restarted if self.mode == "continuing" else np.zeros_like(collided)
        for i, trail in enumerate(self._trails):
            if restarted[i]:
                trail.clear()
            elif jumped[i]:
                trail.append((float("nan"), float("nan")))
            trail.append((float(poses[i, 0]), float(poses[i, 1])))

    def _noise_seeds(self, seed: int | Sequence[int | None] | None) -> list[int] | None:
        """Per-world noise seeds, drawn as the single env's ``reset(seed=...)`` draws them."""
        if seed is None:
            if self._seeded:
                return None
            seed = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seed = [int(seed) + i for i in range(self.num_envs)]
        if len(seed) != self.num_envs:
            raise _rlnn.ArgumentError(f"seed must hold one seed per world ({self.num_envs}), got {len(seed)}")
        self._seeded = True
        return [noise_seed(seeding.np_random(s)[0] if s is not None else self.np_random) for s in seed]

    def _infos(
        self, collided: npt.NDArray[np.bool_], poses: npt.NDArray[np.float32], steps: npt.NDArray[Any], core: dict[str, Any] | None = None
    ) -> dict[str, Any]:
        """The infos of a step (``core``: its core infos) or, without ``core``, of a reset."""
        return every_world(self._all, collided=collided, pose=poses, steps=steps.astype(np.int64), collisions=self._collisions.copy())

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        """Reset every world, or those of ``options["reset_mask"]`` (a bool array); ``seed`` is
        None, an int (world i: ``seed + i``) or one seed per world."""
        if self.closed:
            raise ClosedEnvironmentError("reset() on a closed ObstacleAvoidanceVectorEnv; make a new one")
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        mask = None if options is None else options.get("reset_mask")
        if mask is not None:
            mask = np.ascontiguousarray(mask, dtype=np.bool_)
        obs = self.core.reset(seed=self._noise_seeds(seed), mask=mask)
        reset = self._all if mask is None else mask
        self._autoreset[reset] = False
        self._collisions[reset] = 0
        poses = self.core.poses
        none = np.zeros(self.num_envs, dtype=np.bool_)
        self._record_trails(poses, reset, none)
        return obs, self._infos(none, poses, self.core.steps)

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any], dict[str, Any]]:
        """Step every world (``NEXT_STEP``: reset those whose episode ended on the last step).
        Before the first ``reset`` it raises ``ResetNeeded``, after ``close`` ``ClosedEnvironmentError``."""
        if self.closed:
            raise ClosedEnvironmentError("step() on a closed ObstacleAvoidanceVectorEnv; make a new one")
        if not self._seeded:  # set by the first reset
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        actions = np.asarray(actions)
        if self.core.action_kind == "continuous":
            if actions.dtype.kind == "f":
                actions = np.ascontiguousarray(actions, dtype=np.float32)
        elif actions.dtype != np.int64 and actions.dtype.kind in "iu":
            actions = actions.astype(np.int64)
        next_step = self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset.any()
        reset = self._autoreset.copy() if next_step else None
        obs, rewards, collided, core = self.core.step(actions, reset=reset)
        if reset is not None:
            self._collisions[reset] = 0
        self._collisions += collided
        terminated = core["terminated"]
        steps = core["steps"]
        # A goal task's episodes are truncated by the core too (task.max_steps).
        truncated = core.get("truncated", np.zeros(self.num_envs, dtype=np.bool_))
        if self.max_episode_steps is not None:
            truncated = truncated | ((steps >= self.max_episode_steps) & ~terminated)
        infos = self._infos(collided, core["pose"], steps, core)
        self._record_trails(core["pose"], reset if reset is not None else np.zeros(self.num_envs, dtype=np.bool_), collided)
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            # As SyncVectorEnv: the ended worlds' last observation and info go to final_obs and
            # final_info, and the infos show them freshly reset.
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):  # only the worlds that ended: a few per step at most
                final_obs[i] = obs[i].copy()
            final_info = {k: (done.copy() if k.startswith("_") else v) for k, v in infos.items()}
            obs = self.core.reset(mask=done)
            self._collisions[done] = 0
            poses = self.core.poses
            self._record_trails(poses, done, np.zeros(self.num_envs, dtype=np.bool_))
            infos = self._infos(collided & ~done, poses, self.core.steps)
            infos.update(final_obs=final_obs, _final_obs=done.copy(), final_info=final_info, _final_info=done.copy())
            done = np.zeros(self.num_envs, dtype=np.bool_)
        self._autoreset = done
        return obs, rewards.astype(np.float64), terminated, truncated, infos

    def _frame_goals(self) -> list[Goal] | None:
        """What each world's frame draws of its goal: nothing under the wander task."""
        return None

    def render(self) -> tuple[npt.NDArray[np.uint8], ...] | None:
        """One frame per world (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from rlnn.envs.rendering import Renderer

            lidar = self.core.config["sensors"].get("kind") == "lidar"
            radius = self.core.config["robot"]["diameter"] / 2
            self._renderer = Renderer(self.core.map, radius, self.core.sensor_angles_deg, self.core.sensor_reach, lidar=lidar)
        frames = []
        trails = self._trails or [deque() for _ in range(self.num_envs)]
        goals = self._frame_goals()
        for i, pose in enumerate(self.core.poses):
            offsets = self.core.mover_positions(i) - self.core.mover_origins
            self._renderer.draw(pose, self.core.sensor_distances(i), list(trails[i]), offsets, None if goals is None else goals[i])
            frames.append(self._renderer.rgb())
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        """Drop the renderer."""
        self._renderer = None
