"""Several robots in one world as a PettingZoo ``ParallelEnv`` (issue 16).

Each robot is an agent, ``robot_0`` to ``robot_{N-1}``: it observes its own IR readings, acts
with one of the paper's five actions, and is rewarded by eq. 5. The robots sense each other, and
a contact between two is a collision for both. One step of every robot is one call into Rust,
with the GIL released (:class:`rlnn.Swarm`).

PettingZoo is the optional extra ``rlnn[multi]``: single-robot users never need it, and it
brings nothing rlnn's own code uses.

    from rlnn.envs import MultiRobotEnv
    env = MultiRobotEnv(map="swarm", robots=4, seed=0)
    obs, infos = env.reset(seed=0)
    obs, rewards, terminations, truncations, infos = env.step({a: 0 for a in env.agents})
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from rlnn import _rlnn
from rlnn.envs.observation import observation_box
from rlnn.envs.obstacle_avoidance import action_space

try:
    from pettingzoo import ParallelEnv  # type: ignore[import-untyped, unused-ignore]
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("rlnn.envs.MultiRobotEnv needs PettingZoo: pip install 'rlnn[multi]'") from e

#: Longest trail drawn per robot, in poses.
TRAIL_LENGTH = 200


class MultiRobotEnv(ParallelEnv):  # type: ignore[misc]
    """``robots`` robots on ``map`` (a built-in name, a suite room, a path or an :class:`rlnn.Map`
    listing at least that many ``[[starts]]``, or any number under a goal task with sampled
    starts; default the built-in ``swarm`` hall of 8 starts).

    - ``config``: None, a dict of env settings or an experiment TOML path, as for :class:`rlnn.Env`.
    - ``seed``: the sensor-noise and mover seed until ``reset(seed=...)`` gives another.
    - ``max_steps``: the episode's length, after which every agent is truncated (default 1000,
      one epoch of the paper).
    - ``render_mode``: None, ``"rgb_array"`` (frames drawing every robot, its rays and its
      trail) or ``"human"``.

    - ``task``: None (the config file's ``[task]``, else the paper's wander task) or a dict of
      the ``[task]`` keys, as for :class:`rlnn.Env`, such as ``{"kind": "goal", "goal":
      {"sample": True}}``.

    With ``on_collision = "end-episode"`` a robot that collides is terminated, and the episode
    ends for all (the others truncated): the robots share one world, and stepping some of them
    without the others is not a state the world has.

    Under a goal task every robot has its own goal: its observation ends with its own goal's
    scaled distance and bearing, and its reward is its own progress, reach, collision and time
    terms. A robot's episode ends on reaching its goal, on a collision (``on_collision``
    defaults to ``"end-episode"`` under a goal task) or after ``task.max_steps``; then, as in
    rlnn's own multi-robot training, it begins its next episode (a new goal) at once while the
    others go on, so no agent leaves ``agents`` before ``max_steps`` truncates all. Its info
    that step says how the episode ended (``episode_end``: ``"reached"``, ``"collided"`` or
    ``"timed_out"``; None while it goes on) and holds ``final_observation``, the observation
    the ended episode finished on (the returned one is the new episode's first). Every info
    holds ``is_success`` (the goal reached this step), ``goal_distance`` (metres) and ``goal``
    (float32 x, y) of the episode the step belongs to (the ended one, where one ended; the
    new goal is in the observation and in ``core.goal``).

    A suite room (``nav-000`` .. ``nav-059``) lists two starts: four robots run there with
    ``task={"kind": "goal", "start": {"sample": True}, "goal": {"sample": True}}``, every episode
    starting at a free pose drawn clear of the other robots.
    """

    metadata: dict[str, Any] = {"name": "rlnn_multi_robot_v0", "render_modes": ["human", "rgb_array"], "render_fps": 30, "is_parallelizable": True}

    def __init__(
        self,
        map: Any = "swarm",
        robots: int = 2,
        config: Any = None,
        seed: int | None = None,
        max_steps: int = 1000,
        render_mode: str | None = None,
        task: Mapping[str, Any] | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _rlnn.ArgumentError(f"render_mode must be None, 'human' or 'rgb_array', got {render_mode!r}")
        if isinstance(robots, bool) or not isinstance(robots, (int, np.integer)):
            raise _rlnn.ArgumentError(f"robots must be an int, got {type(robots).__name__}")
        if not isinstance(max_steps, (int, np.integer)) or isinstance(max_steps, bool) or max_steps < 1:
            raise _rlnn.ArgumentError(f"max_steps must be a positive int, got {max_steps!r}")
        self.core = _rlnn.Swarm(map, int(robots), config, seed, task)
        self._goal_task = self.core.task == "goal"
        self.render_mode = render_mode
        self.max_steps = int(max_steps)
        self.possible_agents = [f"robot_{k}" for k in range(self.core.robots)]
        self.agents: list[str] = []
        self._observation_spaces = {a: observation_box(self.core) for a in self.possible_agents}
        self._action_spaces = {a: action_space(self.core) for a in self.possible_agents}
        self._steps = 0
        self._trails: list[deque[tuple[float, float]]] = [deque(maxlen=TRAIL_LENGTH) for _ in self.possible_agents]
        self._renderer: Any = None

    def observation_space(self, agent: str) -> spaces.Box:
        """Every robot's observation: float32 readings in [0, 1], one per sensor (and older
        readings and their changes, as ``core.observation_layout`` lists them)."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete | spaces.Box:
        """The paper's five actions (``Discrete``), or two floats under continuous actions."""
        return self._action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, npt.NDArray[np.float32]], dict[str, dict[str, Any]]]:
        """Every robot back at its start (and the movers too); ``seed`` reseeds the noise."""
        obs = self.core.reset(seed)
        self.agents = list(self.possible_agents)
        self._steps = 0
        for trail, (x, y, _) in zip(self._trails, self.core.pose):
            trail.clear()
            trail.append((float(x), float(y)))
        if self.render_mode == "human":
            self.render()
        infos: dict[str, dict[str, Any]] = {a: {} for a in self.agents}
        goals, distances = self.core.goal, self.core.goal_distance
        if goals is not None and distances is not None:  # a goal task
            for k, a in enumerate(self.agents):
                infos[a] = {"is_success": False, "goal_distance": float(distances[k]), "goal": goals[k].copy()}
        return {a: obs[k] for k, a in enumerate(self.agents)}, infos

    def step(self, actions: dict[str, Any]) -> tuple[
        dict[str, npt.NDArray[np.float32]], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]
    ]:
        """One step of every robot: ``actions`` maps each live agent to its action (0..=4, or
        two floats in [-1, 1] under continuous actions).

        Each action is checked as :class:`rlnn.Env` checks one: an int in range (a numpy integer
        is fine), not a bool, float or string (``TypeError``; out of range ``ArgumentError``),
        the message naming the agent. An agent name that is not a live agent is an
        ``ArgumentError`` too, not ignored.
        """
        if not self.agents:
            raise _rlnn.ArgumentError("the episode is over: call reset() before step()")
        if not isinstance(actions, Mapping):
            raise _rlnn.ArgumentError(f"actions must be a dict of agent name to action, got {type(actions).__name__}")
        live = set(self.agents)
        unknown = [a for a in actions if a not in live]
        if unknown:
            raise _rlnn.ArgumentError(
                f"actions holds an action for {', '.join(map(repr, unknown))}, not an agent; the agents are {self.agents[0]} to {self.agents[-1]}"
            )
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise _rlnn.ArgumentError(f"actions must hold one action per agent; missing {', '.join(missing)}")
        if self.core.action_kind == "continuous":
            pairs = [_rlnn.check_continuous_action(actions[a], f"{a}'s action") for a in self.agents]
            obs, rewards, collided, info = self.core.step(np.array(pairs, dtype=np.float32))
        else:
            n = self.core.num_actions
            indices = [_rlnn.check_action(actions[a], f"{a}'s action", n) for a in self.agents]
            obs, rewards, collided, info = self.core.step(np.array(indices, dtype=np.int64))
        self._steps += 1
        terminated = info["terminated"]
        agents = self.agents
        poses = info["pose"]
        for trail, (x, y, _) in zip(self._trails, poses):
            trail.append((float(x), float(y)))
        infos = {
            a: {"collided": bool(collided[k]), "robot_collision": bool(info["robot_collision"][k]), "pose": tuple(float(v) for v in poses[k])}
            for k, a in enumerate(agents)
        }
        if self._goal_task:
            obs = self._restart_ended_episodes(obs, terminated, collided, info, infos)
            terminated = np.zeros_like(terminated)
        end = self._steps >= self.max_steps or bool(terminated.any())
        out = (
            {a: obs[k] for k, a in enumerate(agents)},
            {a: float(rewards[k]) for k, a in enumerate(agents)},
            {a: bool(terminated[k]) for k, a in enumerate(agents)},
            {a: end and not bool(terminated[k]) for k, a in enumerate(agents)},
            infos,
        )
        if end:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return out

    def _restart_ended_episodes(
        self,
        obs: npt.NDArray[np.float32],
        terminated: npt.NDArray[np.bool_],
        collided: npt.NDArray[np.bool_],
        info: dict[str, Any],
        infos: dict[str, dict[str, Any]],
    ) -> npt.NDArray[np.float32]:
        """Under a goal task: each robot's goal infos, and the next episode of every robot whose
        episode ended this step, in robot order (as rlnn's multi-robot training begins them, so
        the goals drawn are the same); returns the observations with the new episodes' first."""
        for k, a in enumerate(self.agents):
            end = None
            if terminated[k]:
                end = "collided" if collided[k] else "reached"
            elif info["truncated"][k]:
                end = "timed_out"
            infos[a].update(
                is_success=bool(info["is_success"][k]), goal_distance=float(info["goal_distance"][k]), goal=info["goal"][k].copy(), episode_end=end
            )
        for j in np.flatnonzero(terminated | info["truncated"]):
            infos[self.agents[j]]["final_observation"] = obs[j].copy()
            obs[j] = self.core.restart_episode(int(j))
        return obs

    def render(self) -> npt.NDArray[np.uint8] | None:
        """A frame of every robot (``rgb_array``: uint8 ``(height, width, 3)``), or the window;
        under a goal task with each robot's goal, its reach and the shortest path to it."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from rlnn.envs.rendering import Renderer

            self._renderer = Renderer.of(self.core, interactive=self.render_mode == "human")
        offsets = self.core.mover_positions() - self.core.mover_origins
        distances = [self.core.sensor_distances(k) for k in range(self.core.robots)]
        # As the single env draws its episode: each robot's start (its row of starts, where
        # its episode began), goal and reach.
        goals, radius = self.core.goal, self.core.goal_radius
        drawn = None if goals is None or radius is None else [((s[0], s[1]), g, radius) for s, g in zip(self.core.starts, goals)]
        self._renderer.draw_robots(self.core.pose, distances, [list(t) for t in self._trails], offsets, drawn)
        if self.render_mode == "rgb_array":
            return self._renderer.rgb()  # type: ignore[no-any-return]
        self._renderer.show(self.metadata["render_fps"])
        return None

    def close(self) -> None:
        """Close the render window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
