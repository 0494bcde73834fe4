"""Stable-Baselines3 (the optional extra `rlnn[sb3]`): its env checker passes and DQN runs on the
env end to end (whether it learns, over seeds, is bench/learning.py's job: a few thousand steps
are too few to tell). Skipped when stable_baselines3 is not installed."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed (pip install 'rlnn[sb3]')")

import gymnasium as gym  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402

import rlnn  # noqa: E402,F401  (registers the env)
from rlnn.envs import ENV_ID, ObstacleAvoidanceEnv  # noqa: E402


@pytest.mark.parametrize("mode", ["continuing", "episodic"])
def test_sb3_env_checker(mode: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(ObstacleAvoidanceEnv(mode=mode), warn=True)


def test_dqn_runs_a_few_thousand_steps_and_gives_valid_actions_and_finite_q_values() -> None:
    from stable_baselines3 import DQN

    env = gym.make(ENV_ID, mode="episodic")
    model = DQN("MlpPolicy", env, learning_starts=500, buffer_size=5000, train_freq=4, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=3000)
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(int(action))
    q = model.q_net(model.q_net.obs_to_tensor(obs)[0]).detach().numpy()
    assert q.shape == (1, 5) and np.isfinite(q).all()


def test_sb3_make_vec_env() -> None:
    """SB3's own VecEnv of single envs, made from the registered id."""
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(ENV_ID, n_envs=2, seed=0)
    obs = venv.reset()
    assert obs.shape == (2, 8) and obs.dtype == np.float32
    obs, rewards, dones, infos = venv.step(np.array([0, 1]))
    assert rewards.shape == (2,) and len(infos) == 2 and "collisions" in infos[0]
