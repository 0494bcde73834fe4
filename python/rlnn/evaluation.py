"""Greedy evaluation by episodes, the way a navigation benchmark scores a policy.

:func:`rlnn.evaluate_episodes` runs a trained run's network in Rust; :func:`evaluate_policy`
drives :class:`rlnn.Env` from Python with any policy (an SB3 model's ``predict``, a controller,
a network loaded elsewhere) by the same protocol, so that both meet the same episodes: episode
``k`` resets the env with seed ``seed + k`` (its start, goal, sensor noise and movers), then the
policy acts until the goal is reached, a collision ends the episode (the goal task's default
``on_collision = "end-episode"``) or ``task.max_steps`` pass.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from rlnn._rlnn import ArgumentError, Env

#: A policy: the observation (float32) in, an action out (an int, or two numbers in [-1, 1]
#: under continuous actions).
Policy = Callable[[npt.NDArray[np.float32]], Any]

#: The most episodes one evaluation runs, as the Rust evaluator allows.
MAX_EPISODES = 1_000_000


def evaluate_policy(
    policy: Policy,
    *,
    map: Any,
    config: Any = None,
    episodes: int = 10,
    seed: int = 0,
) -> list[dict[str, Any]]:
    """Run ``policy`` for ``episodes`` episodes of the goal task of ``config`` (a config dict,
    TOML path or :func:`rlnn.resolve_config` result, as :class:`rlnn.Env` takes it) on ``map``.
    Returns one dict per episode, with the keys of :func:`rlnn.evaluate_episodes`: ``seed``,
    ``outcome`` ("reached", "collided" or "timeout"), ``start``, ``goal``, ``steps``,
    ``distance``, ``travelled``, ``shortest`` and ``spl``."""
    if not callable(policy):
        raise ArgumentError(f"policy must be a callable from an observation to an action, got {type(policy).__name__}")
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or not 1 <= episodes <= MAX_EPISODES:
        raise ArgumentError(f"episodes must be from 1 to {MAX_EPISODES}, got {episodes!r}")
    env = Env(map=map, config=config)
    if env.task != "goal":
        raise ArgumentError(
            'evaluating by episodes needs a goal task (task.kind = "goal"); a wander run is evaluated by steps'
        )
    return [_episode(env, policy, seed + k) for k in range(int(episodes))]


def _episode(env: Env, policy: Policy, seed: int) -> dict[str, Any]:
    obs = env.reset(seed=seed)
    while True:
        obs, _, collided, info = env.step(policy(obs))
        if info["terminated"] or info["truncated"]:
            break
    outcome = "timeout" if not info["terminated"] else ("collided" if collided else "reached")
    episode = env.episode
    assert episode is not None
    spl = episode.pop("spl_if_reached") if outcome == "reached" else 0.0
    episode.pop("spl_if_reached", None)
    return {"seed": seed, "outcome": outcome, **episode, "spl": spl}


def summarize(records: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """What episode records add up to: ``episodes``, ``success_rate``, ``spl``,
    ``collisions`` (per episode), ``timeouts`` (share of episodes) and ``steps_to_goal`` (mean
    over the successes; NaN when there are none)."""
    if not records:
        raise ArgumentError("summarize needs at least one episode record")
    outcome = np.array([r["outcome"] for r in records])
    reached = outcome == "reached"
    steps = np.array([r["steps"] for r in records], dtype=np.float64)
    return {
        "episodes": float(len(records)),
        "success_rate": float(reached.mean()),
        "spl": float(np.mean([r["spl"] for r in records])),
        "collisions": float((outcome == "collided").mean()),
        "timeouts": float((outcome == "timeout").mean()),
        "steps_to_goal": float(steps[reached].mean()) if reached.any() else float("nan"),
    }
