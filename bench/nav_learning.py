"""The learners side by side on the navigation suite (issue 34, part 4): the RLNN (`rlnn.train`),
Stable-Baselines3's DQN, PPO and SAC, a potential field that needs no learning, and the shortest
path itself, on the same training rooms, step budget and test episodes.

    .venv-sb3/bin/python bench/nav_learning.py                         # 30,000 steps each (~40 min)
    .venv-sb3/bin/python bench/nav_learning.py --steps 200000 --models runs/nav-models
    .venv-sb3/bin/python bench/nav_learning.py --quick --out /tmp/N.md  # tiny (smoke; numbers meaningless)

The venv: ``python3 -m venv .venv-sb3``, ``.venv-sb3/bin/pip install torch stable-baselines3``
(CPU wheels from download.pytorch.org/whl/cpu where it is reachable), and a ``.pth`` file in its
site-packages naming this checkout's ``python/`` folder, whose extension ``scripts/dev-setup.sh``
builds.

Training: every learner takes ``--steps`` env steps on the suite's 40 training rooms
(``rlnn.nav_suite()``, split ``train``), a room drawn anew every 1000 steps: ``epoch_maps`` does it
inside Rust for the RLNN, :class:`TrainingRooms` for SB3 (the episode running at the switch is
truncated there, as an epoch's end cuts the RLNN's). The task is the goal task of docs/RESULTS.md
("Beyond the paper: a goal task") with sampled starts as well as goals (:data:`TASK`). SB3 runs
with torch on one thread, as the RLNN trains on one core:

- DQN on ``rlnn/PointGoal-v0`` twice: as SB3 ships it, and with the RLNN's network and update
  (16 sigmoid units, batch 32, one update per step, learning rate 0.02, gamma 0.95, target sync
  every 1000 updates), which does the same work per step as the RLNN;
- PPO and SAC on ``rlnn/PointGoalContinuous-v0`` as SB3 ships them.

Training time grows with the steps. On this machine's 2 cores, shared with other work, the
default 30,000 steps took the RLNN seconds, SB3 DQN 2 to 3 minutes, PPO 1 and SAC 29 (its
256-unit networks take a gradient step per env step), the evaluation 2; at 200,000 steps that is
about 15 minutes for each DQN, 6 for PPO and over 3 hours for SAC (docs/BENCHMARKS.md has the
rates). ``--learners`` picks some of them.

Evaluation: every policy runs greedily for ``--episodes`` episodes (episode seeds ``--seed`` on)
on each of the 20 test rooms, by ``rlnn.evaluate_policy``'s episode loop, so every learner meets the same
starts and goals. Per tier: success rate, SPL, collisions and timeouts per episode and steps to
goal, with 95% bootstrap intervals (``rlnn.stats``) over the runs: a run is one episode seed of
one training seed, its value the mean over the tier's test rooms. The probability that the RLNN
beats each DQN on the medium tier's success rate comes with its interval. The shortest path
scores SPL 1 by definition; its row gives its mean length per tier.

Throughput: the env steps per second of each learner's training loop and of its whole training
call (setting up its rooms included), measured in this run, beside its success. Build the extension without debug
assertions first (``scripts/dev-setup.sh --main``), or the RLNN's figure is a debug build's.

``--models DIR`` keeps each trained model in DIR and takes back the ones an earlier invocation
left there (same learner, training seed and steps) with the env steps/s they trained at, so a long
training (SAC) can run on its own; the table marks them. It rewrites the section between the
``bench:nav-learning`` markers of ``--out``. Needs torch and stable-baselines3 (the ``sb3``
extra, in a venv of its own, outside CI); without them it says so and exits 0.
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from pathlib import Path

import rlnn
from rlnn.envs import POINT_GOAL_CONTINUOUS_ID, POINT_GOAL_ID
from rlnn.envs.point_goal import CONTINUOUS_ACTIONS
from rlnn.evaluation import summarize
from rlnn.experiments import navigation

from report import write_section

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- bench:nav-learning:start -->", "<!-- bench:nav-learning:end -->"
#: The goal task every learner trains and is evaluated on: sampled starts and goals (1 to 5 m
#: apart), the rest the defaults of docs/RESULTS.md's goal task.
TASK: dict[str, Any] = {"kind": "goal", "goal": {"sample": True}, "start": {"sample": True}}
#: Steps between room switches: one epoch of ``rlnn train``.
ROOM_STEPS = 1000
TIERS = ("easy", "medium", "hard")
#: The learners, in the order they train and are reported.
LEARNERS = ("rlnn", "dqn", "dqn-rlnn", "ppo", "sac")
LABELS = {
    "rlnn": "RLNN (`rlnn.train`, goal config)",
    "dqn": "SB3 DQN (SB3's defaults)",
    "dqn-rlnn": "SB3 DQN (the RLNN's network and update)",
    "ppo": "SB3 PPO (continuous)",
    "sac": "SB3 SAC (continuous)",
    "field": "potential field (no learning)",
}
PolicyFn = Callable[[np.ndarray], Any]


def suite_rooms(split: str) -> list[dict[str, Any]]:
    """The suite's rooms of ``split`` (``"train"`` or ``"test"``), in the suite's order."""
    return [r for r in rlnn.nav_suite() if r["split"] == split]


def rlnn_config(rooms: Sequence[str], steps: int, seed: int) -> dict[str, Any]:
    """The IR learner of ``python -m rlnn.experiments.navigation`` (docs/RESULTS.md, "point-goal
    navigation": today's defaults adapted to goals) on ``rooms``, ``steps`` env steps long."""
    config = navigation.config_of("ir", navigation.Args())
    return {**config, "seed": seed, "epochs": steps // ROOM_STEPS, "steps_per_epoch": ROOM_STEPS, "epoch_maps": list(rooms), "task": TASK}


class TrainingRooms(gym.Env):  # type: ignore[type-arg]
    """A point-goal env that trains on ``rooms`` in turn, for SB3: every ``room_steps`` steps the
    running episode is truncated and the next reset begins in a room drawn uniformly (from
    ``seed``), as ``epoch_maps`` draws one per epoch inside Rust. Each room's env is made once
    (``gymnasium.make(env_id, map=room, task=task)``) and keeps its own episode stream, seeded
    from ``seed`` and the room's place in ``rooms``."""

    def __init__(self, env_id: str, rooms: Sequence[str], task: dict[str, Any], seed: int, room_steps: int = ROOM_STEPS) -> None:
        if not rooms:
            raise ValueError("TrainingRooms needs at least one room")
        self.env_id, self.rooms, self.task, self.seed, self.room_steps = env_id, list(rooms), task, seed, room_steps
        self.envs: dict[int, gym.Env] = {}  # type: ignore[type-arg]
        self.draws = np.random.default_rng(seed)
        self.room = int(self.draws.integers(len(self.rooms)))
        first = self._env(self.room)
        self.observation_space = first.observation_space
        self.action_space = first.action_space
        self.steps = 0
        self.switch = False
        self.visited = [self.rooms[self.room]]

    def _env(self, k: int) -> gym.Env:  # type: ignore[type-arg]
        if k not in self.envs:
            env = gym.make(self.env_id, map=self.rooms[k], task=self.task, disable_env_checker=True)
            env.reset(seed=self.seed * 1000 + k)
            self.envs[k] = env
        return self.envs[k]

    @property
    def room_name(self) -> str:
        """The room the robot is in now."""
        return self.rooms[self.room]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if self.switch:
            self.room = int(self.draws.integers(len(self.rooms)))
            self.visited.append(self.rooms[self.room])
            self.switch = False
        return self._env(self.room).reset()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self._env(self.room).step(action)
        self.steps += 1
        if self.steps % self.room_steps == 0:
            self.switch = True
            truncated = truncated or not terminated
        return obs, float(reward), terminated, truncated, info


#: The potential field's push per sensor at contact: of 0.75, 1 and 1.5 (and turn gains 4/pi and
#: 2/pi, which made no difference), 1 reached the most goals on the training rooms (episode seeds
#: 100 to 102), the test rooms untouched.
FIELD_REPULSION = 1.0


def potential_field(sensor_angles_deg: Sequence[float], repulsion: float = FIELD_REPULSION, turn_gain: float = 4 / math.pi) -> PolicyFn:
    """A controller that needs no learning, for continuous unicycle commands: the sum of a unit
    pull towards the goal's bearing and a push away from each sensor, growing with the square of
    how near its reading is (0 at the reading 1, nothing in range), gives a direction; the robot
    turns towards it (turn rate ``turn_gain`` per radian, clipped to 1) and drives forward by the
    cosine of the angle left to turn (never backwards)."""
    angles = np.radians(np.asarray(sensor_angles_deg, dtype=np.float64))
    away = -np.stack([np.cos(angles), np.sin(angles)], axis=1)
    n = len(angles)

    def act(obs: np.ndarray) -> np.ndarray:
        readings = np.asarray(obs[:n], dtype=np.float64)
        sin_b, cos_b = float(obs[n + 1]), float(obs[n + 2])
        force = np.array([cos_b, sin_b]) + repulsion * ((1.0 - readings) ** 2) @ away
        heading = math.atan2(force[1], force[0])
        turn = max(-1.0, min(1.0, turn_gain * heading))
        forward = max(0.0, math.cos(heading))
        return np.array([forward, turn], dtype=np.float32)

    return act


# ---- the learners' training: each returns (policy, env steps/s of the whole call)


@dataclass
class Trained:
    """A trained policy and the env steps per second of its training: ``rate`` over the whole
    call (the rooms and model set up), ``loop_rate`` over the training loop alone (``None`` where
    not known); ``when`` is the date it trained, if an earlier invocation did (``--models``)."""

    policy: PolicyFn
    rate: float
    loop_rate: float | None
    when: str | None = None


def greedy(model: Any, learner: str) -> PolicyFn:
    """The deterministic policy of a trained model: the RLNN's ``QNetwork.act``, SB3's
    ``predict(deterministic=True)``."""
    if learner == "rlnn":
        return lambda obs: int(model.act(obs))

    def act(obs: np.ndarray) -> Any:
        action, _ = model.predict(obs, deterministic=True)
        return int(action) if learner.startswith("dqn") else action

    return act


def train_rlnn(rooms: Sequence[str], steps: int, seed: int, out: Path | None = None) -> Trained:
    started = time.perf_counter()
    run = rlnn.train(rlnn_config(rooms, steps, seed), progress=False, out=out, overwrite=out is not None)
    rate = steps / (time.perf_counter() - started)
    # The epochs' own wall time: the call also loads and checks every room of epoch_maps first.
    return Trained(greedy(run.model, "rlnn"), rate, steps / float(np.sum(run.wall_seconds)))


def sb3_model(learner: str, env: gym.Env, seed: int) -> Any:  # type: ignore[type-arg]
    """The SB3 model of ``learner`` on ``env`` (see the module docstring for the settings)."""
    import torch
    from stable_baselines3 import DQN, PPO, SAC

    common = {"seed": seed, "device": "cpu", "verbose": 0}
    if learner == "dqn":
        return DQN("MlpPolicy", env, **common)
    if learner == "dqn-rlnn":
        return DQN(
            "MlpPolicy", env, policy_kwargs={"net_arch": [16], "activation_fn": torch.nn.Sigmoid},
            batch_size=32, train_freq=1, gradient_steps=1, learning_starts=32, buffer_size=100_000,
            learning_rate=0.02, gamma=0.95, target_update_interval=1000, **common,
        )
    if learner == "ppo":
        return PPO("MlpPolicy", env, **common)
    if learner == "sac":
        return SAC("MlpPolicy", env, **common)
    raise ValueError(f"unknown SB3 learner {learner!r}")


def sb3_class(learner: str) -> Any:
    from stable_baselines3 import DQN, PPO, SAC

    return {"dqn": DQN, "dqn-rlnn": DQN, "ppo": PPO, "sac": SAC}[learner]


def train_sb3(learner: str, rooms: Sequence[str], steps: int, seed: int, out: Path | None = None) -> Trained:
    import torch

    torch.set_num_threads(1)  # one core, as the RLNN trains
    started = time.perf_counter()
    env_id = POINT_GOAL_ID if learner.startswith("dqn") else POINT_GOAL_CONTINUOUS_ID
    model = sb3_model(learner, TrainingRooms(env_id, rooms, TASK, seed), seed)
    learning = time.perf_counter()
    model.learn(total_timesteps=steps)
    done = time.perf_counter()
    if out is not None:
        model.save(out)
    return Trained(greedy(model, learner), steps / (done - started), steps / (done - learning))


def trained(learner: str, rooms: Sequence[str], steps: int, seed: int, models: Path | None) -> Trained:
    """``learner`` trained for ``steps`` from ``seed``; with ``models``, kept there (the model
    and a ``.rate`` file of its env steps/s and date) and taken from there when an earlier
    invocation left it. A ``.rate`` file holds ``rate [loop_rate] date``."""
    stem = None if models is None else models / f"{learner}-seed{seed}-{steps}"
    rate_file = None if stem is None else stem.with_suffix(".rate")
    if stem is not None and rate_file is not None and rate_file.exists():
        *numbers, when = rate_file.read_text().split()
        if learner == "rlnn":
            model: Any = rlnn.Run.load(stem).model
        else:
            import torch

            torch.set_num_threads(1)
            model = sb3_class(learner).load(stem.with_suffix(".zip"), device="cpu")
        loop = float(numbers[1]) if len(numbers) > 1 else None
        return Trained(greedy(model, learner), float(numbers[0]), loop, when)
    if stem is not None:
        stem.parent.mkdir(parents=True, exist_ok=True)
    t = train_rlnn(rooms, steps, seed, stem) if learner == "rlnn" else train_sb3(learner, rooms, steps, seed, stem)
    if rate_file is not None:
        rate_file.write_text(f"{t.rate} {t.loop_rate} {dt.date.today().isoformat()}\n")
    return t


def continuous(learner: str) -> bool:
    return learner in ("ppo", "sac", "field")


def env_config(learner: str) -> dict[str, Any] | None:
    """The env settings ``learner`` is evaluated under: the RLNN's own (its observation ends
    with its last action), continuous commands for the continuous learners, else the defaults."""
    if learner == "rlnn":
        return dict(rlnn_config([], ROOM_STEPS, 0)["env"])
    return {"actions": dict(CONTINUOUS_ACTIONS)} if continuous(learner) else None


# ---- evaluation and its statistics


def evaluate(policy: PolicyFn, rooms: Sequence[dict[str, Any]], config: dict[str, Any] | None, episodes: int, seed: int) -> dict[str, list[dict[str, Any]]]:
    """The episode records of ``policy`` on each room, by room name: episode ``k`` seeded
    ``seed + k`` (``rlnn.evaluate_policy``), the env under ``config`` (:func:`env_config`)."""
    return {
        room["name"]: rlnn.evaluate_policy(policy, map=room["name"], config=config, task=TASK, episodes=episodes, seed=seed)
        for room in rooms
    }


@dataclass
class Scores:
    """One learner's per-run values on one tier: a run is an (episode seed, training seed)
    pair, its value the mean over the tier's test rooms."""

    success: list[float] = field(default_factory=list)
    spl: list[float] = field(default_factory=list)
    collisions: list[float] = field(default_factory=list)
    timeouts: list[float] = field(default_factory=list)
    #: The mean steps of the reached episodes; NaN for a run without one.
    steps_to_goal: list[float] = field(default_factory=list)
    shortest: list[float] = field(default_factory=list)


def tier_scores(per_seed: Sequence[dict[str, list[dict[str, Any]]]], rooms: Sequence[dict[str, Any]], tier: str) -> Scores:
    """The runs of one tier from the records of each training seed (room name -> records):
    for each episode seed, ``rlnn.evaluation.summarize`` of that episode on each of the tier's
    rooms."""
    names = [r["name"] for r in rooms if r["tier"] == tier]
    s = Scores()
    for records in per_seed:
        for e in range(len(records[names[0]])):
            eps = [records[n][e] for n in names]
            summary = summarize(eps)
            s.success.append(summary["success_rate"])
            s.spl.append(summary["spl"])
            s.collisions.append(summary["collisions"])
            s.timeouts.append(summary["timeouts"])
            s.steps_to_goal.append(summary["steps_to_goal"])
            s.shortest.append(float(np.mean([x["shortest"] for x in eps])))
    return s


def cell(values: Sequence[float], digits: int = 2) -> str:
    """The mean of ``values`` with its 95% bootstrap interval where there are several that are
    finite; a dash where none is."""
    from rlnn import stats  # scipy takes seconds to import: only once there is a table to fill

    x = np.asarray([v for v in values if math.isfinite(v)], dtype=np.float64)
    if x.size == 0:
        return "-"
    if x.size == 1:
        return f"{x[0]:.{digits}f}"
    i = stats.interval(x, "mean")
    return f"{i.estimate:.{digits}f} [{i.low:.{digits}f}, {i.high:.{digits}f}]"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=30_000, help="env steps of every learner's training (a multiple of 1000)")
    ap.add_argument("--episodes", type=int, default=10, help="episodes per test room")
    ap.add_argument("--seed", type=int, default=0, help="first episode seed (episodes use seed .. seed + episodes - 1)")
    ap.add_argument("--train-seeds", type=int, nargs="+", default=[0], help="training seeds of every learner")
    ap.add_argument("--learners", nargs="+", choices=LEARNERS, default=list(LEARNERS), help="the learners to train (the potential field and the shortest path always run)")
    ap.add_argument("--models", type=Path, default=None, help="keep trained models here, and take those an earlier invocation left (same learner, seed and steps)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "BENCHMARKS.md")
    ap.add_argument("--quick", action="store_true", help="1,000 steps, 2 episodes on one test room per tier: checks the script runs")
    a = ap.parse_args(argv)
    if a.steps < ROOM_STEPS or a.steps % ROOM_STEPS or a.episodes < 1:
        ap.error("--steps must be a positive multiple of 1000 and --episodes at least 1")
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError:
        print("torch / stable-baselines3 not installed (pip install '.[sb3]' in a venv of its own): nothing to compare.")
        return 0
    from rlnn import stats  # after the argument checks: scipy takes seconds to import

    started = time.perf_counter()
    train_rooms = [r["name"] for r in suite_rooms("train")]
    test_rooms = suite_rooms("test")
    if a.quick:
        a.steps, a.episodes = ROOM_STEPS, 2
        test_rooms = [next(r for r in test_rooms if r["tier"] == t) for t in TIERS]

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - started:7.1f}s] {msg}", flush=True)

    angles = rlnn.Env("paper").sensor_angles_deg
    records: dict[str, list[dict[str, list[dict[str, Any]]]]] = {}
    rates: dict[str, list[float]] = {}
    loops: dict[str, list[float | None]] = {}
    earlier: dict[str, str] = {}
    for learner in a.learners:
        for seed in a.train_seeds:
            got = trained(learner, train_rooms, a.steps, seed, a.models)
            rates.setdefault(learner, []).append(got.rate)
            loops.setdefault(learner, []).append(got.loop_rate)
            if got.when:
                earlier[learner] = got.when
            log(f"{learner} seed {seed}: {'trained' if got.when is None else 'loaded from ' + str(a.models)}, {got.rate:,.0f} env steps/s")
            records.setdefault(learner, []).append(evaluate(got.policy, test_rooms, env_config(learner), a.episodes, a.seed))
            log(f"{learner} seed {seed}: evaluated")
    records["field"] = [evaluate(potential_field(angles), test_rooms, env_config("field"), a.episodes, a.seed)]
    log("potential field: evaluated")
    wall = time.perf_counter() - started

    shown = [*a.learners, "field"]
    scores = {(k, t): tier_scores(records[k], test_rooms, t) for k in shown for t in TIERS}
    lines = [
        BEGIN,
        "## The learners side by side on the navigation suite" + (" (QUICK RUN: numbers meaningless)" if a.quick else ""),
        "",
        f"`.venv-sb3/bin/python bench/nav_learning.py{' --quick' if a.quick else f' --steps {a.steps} --episodes {a.episodes} --seed {a.seed}'}"
        f"{'' if a.quick or a.train_seeds == [0] else ' --train-seeds ' + ' '.join(map(str, a.train_seeds))}`, "
        f"{dt.date.today().isoformat()}, {wall / 60:.1f} min on this machine. Each learner trained {a.steps:,} env steps "
        f"(training seed{'s' if len(a.train_seeds) > 1 else ''} {', '.join(map(str, a.train_seeds))}) on the suite's "
        f"{len(train_rooms)} training rooms, a room drawn every {ROOM_STEPS} steps, then ran greedily for {a.episodes} "
        f"episodes (seeds {a.seed} to {a.seed + a.episodes - 1}) on each of {len(test_rooms)} test rooms: sampled starts "
        "and goals 1 to 5 m apart, 400 steps at most, a collision ends the episode. Intervals: 95% bootstrap over the "
        "runs (one per episode seed and training seed, each the mean over the tier's test rooms).",
        "",
        "| learner | env steps/s, training loop | env steps/s, whole call | loop x SB3 DQN (RLNN's update) |",
        "|---|---|---|---|",
    ]

    def mean_rate(values: Sequence[float | None]) -> float | None:
        return None if any(v is None for v in values) else float(np.mean([v for v in values if v is not None]))

    base = mean_rate(loops["dqn-rlnn"]) if "dqn-rlnn" in loops else None
    for k in a.learners:
        whole, loop = float(np.mean(rates[k])), mean_rate(loops[k])
        note = f" (trained {earlier[k]}, an earlier invocation)" if k in earlier else ""
        ratio = f"{loop / base:,.1f}x" if loop is not None and base else "-"
        lines.append(f"| {LABELS[k]}{note} | {'-' if loop is None else f'{loop:,.0f}'} | {whole:,.0f} | {ratio} |")
    for t in TIERS:
        n = sum(r["tier"] == t for r in test_rooms)
        lines += [
            "",
            f"**{t.capitalize()} tier** ({n} test room{'s' if n > 1 else ''}):",
            "",
            "| learner | success | SPL | collisions/episode | timeouts/episode | steps to goal |",
            "|---|---|---|---|---|---|",
        ]
        for k in shown:
            s = scores[(k, t)]
            lines.append(f"| {LABELS[k]} | {cell(s.success)} | {cell(s.spl)} | {cell(s.collisions)} | {cell(s.timeouts)} | {cell(s.steps_to_goal, 0)} |")
        shortest = scores[(shown[0], t)].shortest
        lines.append(f"| shortest path (SPL 1 by definition) | 1 | 1 | 0 | 0 | mean length {float(np.mean(shortest)):.2f} m |")
    if "rlnn" in a.learners:
        lines.append("")
        for k in ("dqn", "dqn-rlnn"):
            if k not in a.learners:
                continue
            ours, theirs = scores[("rlnn", "medium")].success, scores[(k, "medium")].success
            poi = stats.probability_of_improvement(ours, theirs) if len(ours) > 1 else None
            lines.append(
                f"- Medium tier, P(RLNN's success > {LABELS[k]}'s): {poi if poi else '-'} "
                f"(success {np.mean(ours):.2f} against {np.mean(theirs):.2f})."
            )
        ours_loop = mean_rate(loops["rlnn"])
        if base and ours_loop and "dqn-rlnn" not in earlier:
            whole = float(np.mean(rates["rlnn"])) / float(np.mean(rates["dqn-rlnn"]))
            lines.append(
                f"- Training throughput, measured side by side in this run: the RLNN's training loop at "
                f"{ours_loop / base:,.0f}x SB3 DQN's with the same update, {whole:,.0f}x over the whole call (goal: 300x)."
            )
    lines.append(END)
    block = "\n".join(lines)
    print(block)
    write_section(a.out, block, BEGIN, END)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
