"""Point-goal navigation as a native ``gymnasium.vector.VectorEnv``: n worlds stepped in one Rust
call (``rlnn.VecEnv`` with a goal task), each with its own goals."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from gymnasium.vector import AutoresetMode

from rlnn._rlnn import VecEnv
from rlnn.envs.obstacle_avoidance import EnvConfigLike, MapLike
from rlnn.envs.point_goal import goal_env_args
from rlnn.envs.vector import ObstacleAvoidanceVectorEnv, every_world

if TYPE_CHECKING:
    from rlnn.envs.rendering import Goal

__all__ = ["PointGoalVectorEnv"]


class PointGoalVectorEnv(ObstacleAvoidanceVectorEnv):
    """``num_envs`` copies of :class:`~rlnn.envs.PointGoalEnv` stepped in one Rust call: the
    vector entry point of ``rlnn/PointGoal-v0`` and ``rlnn/PointGoalContinuous-v0``.

    The task, spaces, rewards and episode ends are those of the single env; each world draws its
    own goals. Observations are float32 ``(num_envs, readings + 3)``, actions an int array
    ``(num_envs,)`` or under continuous actions a float array ``(num_envs, 2)``. Infos are dicts
    of arrays, each key with its ``_key`` mask: the single env's ``is_success``, ``goal_distance``
    (metres), ``goal`` (float32 ``(num_envs, 2)``), ``collided``, ``pose`` and ``steps``. A world
    is terminated on reaching its goal (or on a collision, under ``on_collision =
    "end-episode"``, the goal task's default) and truncated after ``task.max_steps``; it is then
    reset as ``autoreset_mode`` says (default ``NEXT_STEP``), beginning a new episode with a new
    goal. ``reset(seed=s)`` seeds world ``i`` as the single env's ``reset(seed=s + i)`` would, so
    this env gives the same episodes as a ``SyncVectorEnv`` of single envs.

    Arguments:
        num_envs: Number of worlds.
        map, task, config, start, actions: As for :class:`~rlnn.envs.PointGoalEnv`.
        max_episode_steps: None (the default: ``task.max_steps`` truncates) or a step limit that
            truncates too.
        render_mode: None or ``"rgb_array"`` (a tuple of one frame per world, each with its
            robot's trail, its goal, the goal's reach and the shortest path from the episode's
            start, as the single env draws it).
        autoreset_mode: As for :class:`~rlnn.envs.ObstacleAvoidanceVectorEnv`.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 30, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        map: MapLike = "paper",
        task: Mapping[str, Any] | None = None,
        config: EnvConfigLike = None,
        start: Sequence[float] | None = None,
        actions: Mapping[str, Any] | None = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            from rlnn import _rlnn

            raise _rlnn.ArgumentError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        map, config, goal = goal_env_args(map, task, config, start, actions)
        core = VecEnv(num_envs, map, config=config, task=goal)
        self.mode = "continuing" if core.config["on_collision"] == "reset-to-start" else "episodic"
        self._setup(core, render_mode, max_episode_steps, autoreset_mode)

    def _frame_goals(self) -> list[Goal]:
        """Each world's episode as its frame draws it: its start (where the episode began), its
        goal and the reach radius."""
        goals, radius = self.core.goals, self.core.goal_radius
        assert goals is not None and radius is not None, "a goal task's VecEnv has goals"
        return [((float(s[0]), float(s[1])), (float(g[0]), float(g[1])), radius) for s, g in zip(self.core.starts, goals)]

    def _infos(
        self, collided: npt.NDArray[np.bool_], poses: npt.NDArray[np.float32], steps: npt.NDArray[Any], core: dict[str, Any] | None = None
    ) -> dict[str, Any]:
        """The single env's info keys, one row per world: after a reset no world has succeeded."""
        all_ = self._all
        if core is not None:
            success, distances, goals = core["is_success"], core["goal_distance"], core["goal"]
        else:
            success, distances, goals = np.zeros(self.num_envs, dtype=np.bool_), self.core.goal_distances, self.core.goals
        assert distances is not None and goals is not None, "a goal task's VecEnv reads goals"
        return every_world(
            all_,
            is_success=success,
            goal_distance=distances.astype(np.float64),
            goal=goals,
            collided=collided,
            pose=poses,
            steps=steps.astype(np.int64),
        )
