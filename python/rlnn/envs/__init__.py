"""Gymnasium environments over rlnn's Rust core.

- :class:`ObstacleAvoidanceEnv`: one robot, ``gymnasium.Env``.
- :class:`ObstacleAvoidanceVectorEnv`: n robots stepped together in Rust, a native
  ``gymnasium.vector.VectorEnv``.
- :class:`MultiRobotEnv`: n robots in one world, a PettingZoo ``ParallelEnv`` (needs the
  ``rlnn[multi]`` extra).

Both are registered (by ``import rlnn``) as ``"rlnn/ObstacleAvoidance-v0"``::

    env = gymnasium.make("rlnn/ObstacleAvoidance-v0", mode="episodic")
    envs = gymnasium.make_vec("rlnn/ObstacleAvoidance-v0", num_envs=64,
                              vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

import gymnasium

from rlnn.envs.obstacle_avoidance import MODES, ObstacleAvoidanceEnv
from rlnn.envs.vector import ObstacleAvoidanceVectorEnv

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "MODES", "MultiRobotEnv", "ObstacleAvoidanceEnv", "ObstacleAvoidanceVectorEnv", "register_envs"]


def __getattr__(name: str) -> object:
    # The PettingZoo env imports PettingZoo (the optional extra rlnn[multi]): only when asked for.
    if name == "MultiRobotEnv":
        from rlnn.envs.multi_robot import MultiRobotEnv

        return MultiRobotEnv
    raise AttributeError(f"module 'rlnn.envs' has no attribute {name!r}")

#: The Gymnasium id of the env.
ENV_ID = "rlnn/ObstacleAvoidance-v0"
#: One epoch of the paper (section 4.2: "one epoch includes 1000 steps").
MAX_EPISODE_STEPS = 1000


def register_envs() -> None:
    """Register :data:`ENV_ID` with Gymnasium (done by ``import rlnn``; calling again is a no-op)."""
    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(
        id=ENV_ID,
        entry_point="rlnn.envs.obstacle_avoidance:ObstacleAvoidanceEnv",
        vector_entry_point="rlnn.envs.vector:ObstacleAvoidanceVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
