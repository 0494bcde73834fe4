"""bench/nav_learning.py, the learners side by side on the navigation suite: its room-switching
wrapper, its potential field and its statistics run everywhere; the script end to end (``--quick``)
only where torch and stable-baselines3 are installed (the ``sb3`` extra, outside CI)."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

import nav_learning as nl  # noqa: E402
import rlnn  # noqa: E402
from rlnn.envs import POINT_GOAL_CONTINUOUS_ID, POINT_GOAL_ID  # noqa: E402


def run_script(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(ROOT / "bench" / "nav_learning.py"), *args], capture_output=True, text=True, timeout=timeout)


def test_training_rooms_truncates_the_episode_and_draws_a_new_room_every_1000_steps() -> None:
    rooms = [r["name"] for r in nl.suite_rooms("train")]
    env = nl.TrainingRooms(POINT_GOAL_ID, rooms, nl.TASK, seed=3)
    actions = np.random.default_rng(0).integers(0, 5, size=3000)
    env.reset(seed=3)
    in_room, cut = [], []
    for t, a in enumerate(actions, start=1):
        in_room.append(env.room_name)
        _, _, terminated, truncated, _ = env.step(int(a))
        if t % 1000 == 0:
            cut.append(terminated or truncated)
        if terminated or truncated:
            env.reset()
    assert cut == [True, True, True]
    # One room for each 1000 steps, drawn from the training rooms, and only switched at those steps.
    assert [in_room[i] for i in (0, 1000, 2000)] == env.visited[:3]
    assert all(in_room[i] == in_room[i - 1] for i in range(1, 3000) if i % 1000), "a room switched inside a stretch"
    assert set(env.visited) <= set(rooms) and len(env.visited) == 4
    again = nl.TrainingRooms(POINT_GOAL_ID, rooms, nl.TASK, seed=3)
    assert again.room_name == env.visited[0]


def test_training_rooms_draws_another_sequence_for_another_seed() -> None:
    rooms = [r["name"] for r in nl.suite_rooms("train")]

    def sequence(seed: int) -> list[str]:
        env = nl.TrainingRooms(POINT_GOAL_CONTINUOUS_ID, rooms, nl.TASK, seed=seed, room_steps=10)
        env.reset(seed=seed)
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.float32))
            if terminated or truncated:
                env.reset()
        return env.visited

    assert sequence(0) == sequence(0)
    assert sequence(0) != sequence(1)


def test_the_potential_field_reaches_most_goals_in_an_open_training_room_and_standing_still_none() -> None:
    room = next(r["name"] for r in nl.suite_rooms("train") if r["kind"] == "open" and r["tier"] == "easy")
    env = gym.make(POINT_GOAL_CONTINUOUS_ID, map=room, task=nl.TASK)
    field = nl.potential_field(rlnn.Env("paper").sensor_angles_deg)

    def successes(policy: nl.PolicyFn) -> int:
        reached = 0
        for seed in range(10):
            obs, _ = env.reset(seed=seed)
            while True:
                obs, _, terminated, truncated, info = env.step(policy(obs))
                if terminated or truncated:
                    reached += info["is_success"]
                    break
        return reached

    assert successes(field) >= 7
    assert successes(lambda obs: np.zeros(2, dtype=np.float32)) == 0


def record(outcome: str, steps: int, spl: float, shortest: float = 2.0) -> dict[str, object]:
    return {"seed": 0, "outcome": outcome, "steps": steps, "travelled": 0.0, "shortest": shortest, "spl": spl}


def test_tier_scores_average_each_episode_seed_over_the_tiers_rooms() -> None:
    rooms = [{"name": "a", "tier": "easy"}, {"name": "b", "tier": "easy"}, {"name": "c", "tier": "hard"}]
    records = {
        "a": [record("reached", 40, 0.8), record("collided", 10, 0.0)],
        "b": [record("timeout", 400, 0.0), record("collided", 5, 0.0, shortest=4.0)],
        "c": [record("reached", 100, 1.0), record("reached", 60, 0.5)],
    }
    easy = nl.tier_scores([records], rooms, "easy")
    assert easy.success == [0.5, 0.0]
    assert easy.spl == [0.4, 0.0]
    assert easy.collisions == [0.0, 1.0] and easy.timeouts == [0.5, 0.0]
    assert easy.steps_to_goal[0] == 40 and math.isnan(easy.steps_to_goal[1])
    assert easy.shortest == [2.0, 3.0]
    # A second training seed adds its episode seeds as further runs.
    assert len(nl.tier_scores([records, records], rooms, "hard").success) == 4
    # No reached episode at all: no steps to goal to show.
    assert nl.cell([math.nan, math.nan]) == "-"
    assert nl.cell([0.5]) == "0.50"
    assert nl.cell([0.0, 1.0, 1.0, 0.0]).startswith("0.50 [")


def test_nav_learning_refuses_partial_room_stretches() -> None:
    r = run_script("--steps", "1500")
    assert r.returncode == 2
    assert "multiple of 1000" in r.stderr


def _has_sb3() -> bool:
    return all(importlib.util.find_spec(m) is not None for m in ("torch", "stable_baselines3"))


def test_nav_learning_without_torch_says_so_and_leaves_the_file_alone(tmp_path: Path) -> None:
    if _has_sb3():
        pytest.skip("torch is installed here: the quick run below covers the script")
    out = tmp_path / "BENCHMARKS.md"
    out.write_text("# Benchmarks\n")
    r = run_script("--quick", "--out", str(out))
    assert r.returncode == 0 and "not installed" in r.stdout
    assert out.read_text() == "# Benchmarks\n"


@pytest.mark.skipif(not _has_sb3(), reason="torch / stable-baselines3 not installed (the sb3 extra)")
def test_nav_learning_quick_replaces_its_section_with_every_learner_and_tier(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    out.write_text(f"# Benchmarks\n\nkept\n\n{nl.BEGIN}\nan older run\n{nl.END}\n\nkept too\n")
    r = run_script("--quick", "--out", str(out), timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    text = out.read_text()
    assert text.startswith("# Benchmarks\n\nkept\n\n") and text.endswith("\n\nkept too\n")
    assert text.count(nl.BEGIN) == 1 and "an older run" not in text
    section = text.split(nl.BEGIN)[1]
    for tier in nl.TIERS:
        assert f"**{tier.capitalize()} tier**" in section
    for label in nl.LABELS.values():
        # One row per tier, plus the throughput row for the learners that train.
        assert section.count(f"| {label} |") == (3 if label == nl.LABELS["field"] else 4), label
    assert section.count("| shortest path (SPL 1 by definition) |") == 3
    assert "P(RLNN's success > SB3 DQN" in section and "Training throughput" in section


def test_a_kept_model_is_taken_back_with_its_rate_and_acts_as_it_did(tmp_path: Path) -> None:
    rooms = [r["name"] for r in nl.suite_rooms("train")][:3]
    first = nl.trained("rlnn", rooms, 1000, 5, tmp_path)
    again = nl.trained("rlnn", rooms, 1000, 5, tmp_path)
    assert first.when is None and again.when is not None
    assert again.rate == first.rate
    obs = np.random.default_rng(0).random((50, 8 + 3 + 5)).astype(np.float32)  # readings, goal, last action
    assert [first.policy(o) for o in obs] == [again.policy(o) for o in obs]
    # Another seed is another model, trained afresh.
    assert nl.trained("rlnn", rooms, 1000, 6, tmp_path).when is None


def test_the_benchmark_meets_the_episodes_of_the_rust_evaluator(tmp_path: Path) -> None:
    """Every learner is scored by one protocol: the RLNN's records from the benchmark's own
    evaluation equal ``rlnn.evaluate_episodes`` of its run folder, episode for episode."""
    rooms = nl.suite_rooms("test")
    picked = [next(r for r in rooms if r["tier"] == t) for t in nl.TIERS]
    got = nl.trained("rlnn", [r["name"] for r in nl.suite_rooms("train")][:3], 2000, 0, tmp_path)
    ours = nl.evaluate(got.policy, picked, nl.env_config("rlnn"), 4, 7)
    for room in picked:
        assert ours[room["name"]] == rlnn.evaluate_episodes(tmp_path / "rlnn-seed0-2000", map=room["name"], episodes=4, seed=7)
    # The continuous learners meet the same starts and goals.
    field = nl.evaluate(nl.potential_field(rlnn.Env("paper").sensor_angles_deg), picked, nl.env_config("field"), 4, 7)
    for room in picked:
        assert [(r["start"], r["goal"], r["shortest"]) for r in field[room["name"]]] == [(r["start"], r["goal"], r["shortest"]) for r in ours[room["name"]]]
