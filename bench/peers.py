"""The peers of bench/run.py that are not ours: IR-SIM (headless) on the paper map, and
Stable-Baselines3 DQN on rlnn's gymnasium env. Both are optional: a missing one returns None
(and, for SB3, leaves a note)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import gymnasium
import rlnn

from measure import timed_rate


IRSIM_YAML = """world:
  height: {h}
  width: {w}
  step_time: 0.1
  sample_time: 0.1
  offset: [0, 0]
  collision_mode: 'stop'
robot:
  - kinematics: {{name: 'diff'}}
    shape: {{name: 'circle', radius: 0.25}}
    state: [{sx}, {sy}, {st}]
    vel_min: [-1, -2]
    vel_max: [1, 2]
    goal: [{gx}, {gy}, 0]
    sensors:
      - name: 'lidar2d'
        range_min: 0
        range_max: {range_max}
        angle_range: 6.2832
        number: {beams}
obstacle:
{obstacles}
"""


def irsim_world(path: Path, beams: int = 8, range_max: float = 1.05) -> None:
    """The paper map as an IR-SIM world: circles as circles, everything else (and the four
    walls) as polygons; a diff-drive disc robot with a 360-degree lidar of ``beams`` beams
    reaching ``range_max`` from its centre (by default 8 reaching 0.8 m past its 0.25 m body,
    the IR ring's reach)."""
    from numpy_env import obstacle_polygons

    m = rlnn.load_map("paper")
    discs, polys = obstacle_polygons(m.obstacles)
    w, h, t = m.width, m.height, 0.1
    polys = list(polys) + [
        np.array([[-t, -t], [w + t, -t], [w + t, 0], [-t, 0]]),
        np.array([[-t, h], [w + t, h], [w + t, h + t], [-t, h + t]]),
        np.array([[-t, 0], [0, 0], [0, h], [-t, h]]),
        np.array([[w, 0], [w + t, 0], [w + t, h], [w, h]]),
    ]
    lines = []
    for x, y, r in discs:
        lines.append(f"  - shape: {{name: 'circle', radius: {r}}}\n    state: [{x}, {y}, 0]")
    for p in polys:
        verts = ", ".join(f"[{a:.4f}, {b:.4f}]" for a, b in p)
        lines.append(f"  - shape: {{name: 'polygon', vertices: [{verts}]}}\n    state: [0, 0, 0]")
    sx, sy, st = m.start
    path.write_text(
        IRSIM_YAML.format(
            h=h, w=w, sx=sx, sy=sy, st=st, gx=w - 1, gy=h - 1, obstacles="\n".join(lines),
            beams=beams, range_max=range_max,
        )
    )


def bench_irsim(n: int, actions: np.ndarray, workdir: Path, beams: int = 8, range_max: float = 1.05) -> float | None:
    """IR-SIM's env steps/s on the paper scene (``irsim_world``), or None where it is not
    installed."""
    try:
        import irsim
    except ImportError:
        return None
    import logging

    logging.disable(logging.WARNING)
    try:
        from loguru import logger

        logger.remove()
    except Exception:
        pass
    world = workdir / f"irsim_paper_{beams}.yaml"
    irsim_world(world, beams, range_max)
    env = irsim.make(str(world), display=False)
    # The five actions as body velocities (v m/s, w rad/s), the same as rlnn's wheel speeds.
    vw = [np.array([[0.5], [0.0]]), np.array([[0.375], [-0.714]]), np.array([[0.375], [0.714]]),
          np.array([[0.0], [-1.429]]), np.array([[0.0], [1.429]])]
    acts = actions.tolist()

    def step(i: int) -> None:
        env.step(vw[acts[i]])
        env.get_lidar_scan()
        if env.done():
            env.reset()

    return timed_rate(step, n)


def bench_sb3(steps: int, notes: list[str], exploration: str = "epsilon", seed: int = 0) -> tuple[float, list[int]] | None:
    """Env steps/s of Stable-Baselines3 DQN with the paper's network on rlnn's gymnasium env,
    and its collisions per 1000 steps (torch and stable-baselines3 are optional; a note says
    when they are missing). ``exploration``: ``"epsilon"`` (SB3's default epsilon-greedy
    schedule) or ``"boltzmann"`` (rlnn's: softmax of Q / T, T = max(0.001, 0.2 * 0.97^epoch)
    with 1000-step epochs), so the learners can be compared with the same exploration. ``seed``
    seeds SB3 (its networks, replay sampling, the env) and the Boltzmann draws."""
    try:
        import torch
        from stable_baselines3 import DQN
        from stable_baselines3.common.callbacks import BaseCallback
    except ImportError:
        if not any(n.startswith("torch") for n in notes):
            notes.append("torch / stable-baselines3 not installed: SB3 DQN not run (optional).")
        return None

    class Collisions(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.per_1000: list[int] = []
            self.count = 0

        def _on_step(self) -> bool:
            self.count += int(self.locals["infos"][0]["collided"])
            if self.num_timesteps % 1000 == 0:
                self.per_1000.append(self.count)
                self.count = 0
            return True

    class BoltzmannDQN(DQN):
        """DQN acting by rlnn's Boltzmann rule instead of epsilon-greedy."""

        def _sample_action(self, learning_starts, action_noise=None, n_envs=1):  # type: ignore[no-untyped-def]
            t = max(0.001, 0.2 * 0.97 ** (self.num_timesteps // 1000))
            with torch.no_grad():
                obs = self.policy.obs_to_tensor(self._last_obs)[0]
                p = torch.softmax(self.q_net(obs) / t, dim=1).cpu().numpy().astype(np.float64)
            p /= p.sum(axis=1, keepdims=True)
            action = np.array([self._rng.choice(p.shape[1], p=row) for row in p])
            return action, action

    torch.set_num_threads(1)  # one core, as `rlnn train`
    env = gymnasium.make("rlnn/ObstacleAvoidance-v0")
    cls = BoltzmannDQN if exploration == "boltzmann" else DQN
    model = cls(
        "MlpPolicy", env, policy_kwargs={"net_arch": [16], "activation_fn": torch.nn.Sigmoid},
        batch_size=32, train_freq=1, gradient_steps=1, learning_starts=32, buffer_size=100_000,
        learning_rate=0.02, gamma=0.95, seed=seed, device="cpu", verbose=0,
    )
    model._rng = np.random.default_rng(seed)  # type: ignore[attr-defined]
    cb = Collisions()
    t = time.perf_counter()
    model.learn(total_timesteps=steps, callback=cb)
    return steps / (time.perf_counter() - t), cb.per_1000
