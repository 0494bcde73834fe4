"""Beyond one robot on the navigation suite (issue 34, section 5): four robots with goals, one
shared network, against one robot.

    python -m rlnn.experiments.multi_goal [--seeds K] [--epochs N] [--episodes E] [--out DIR]

Trains the RLNN on the goal task in the suite rooms ``ROOMS`` (one of them each epoch, drawn from
the run seed), two ways: four robots in one room feeding one network and replay buffer
(``env.robots = 4``, ``learners = "shared"``), and one robot alone for the same world steps, so
the same steps per robot; the shared network learns from four times the transitions, so one robot
with four times the steps per epoch (the same transitions and exploration schedule) is measured
too. A suite
room lists two starts, so every episode starts at a free pose drawn in the room
(``task.start.sample``) and goes to a goal drawn 1 to 5 m away with a collision-free path
(``task.goal.sample``); when a robot's episode ends (goal reached, collision, or
``task.max_steps``), it begins its next one while the others go on.

Then each trained network drives greedily, in each room, one robot alone and four robots at once
(whatever it was trained with, so that what the network learned is told apart from the traffic
it meets): every robot runs episodes until each has ended ``E`` of them (the ones that finish
first go on driving, as traffic for the rest); sensor noise, starts and goals are seeded by the
run seed.
Seeds are the report seeds 200 .. 200+K-1: no default was tuned on them. Writes to ``DIR``
(default ``results/multi_goal/``):

- ``summary.md``: per room, setting and robots driven, the greedy success rate, collisions with
  robots and with the rest per episode, and timeouts (mean over seeds [95% bootstrap interval]);
  the probability that the shared network's four robots succeed more often than a lone robot,
  and than the other networks driving four robots; and the training
  episodes of the last epochs (success, SPL, robot-robot collisions per episode, and the spread
  of success over the four robots, from ``robots.csv``);
- ``runs/<setting>-<seed>/``: every run's folder.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import rlnn
from rlnn import stats
from rlnn.experiments import _args, _runs

#: The first report seed (docs/RESULTS.md: defaults were chosen on seeds 0-31, the goal task's
#: progress reward on 0-2).
FIRST_SEED = 200
#: Two easy training rooms of the suite (``rlnn maps --suite nav``): an open one and one with
#: movers, each 8 m square with two starts and three goals.
ROOMS = ("nav-000", "nav-003")
#: Robots of the shared-network setting, against one.
ROBOTS = 4
#: The settings trained, in the order of the tables: (name, robots, steps per epoch as a multiple
#: of ``--steps-per-epoch``).
SETTINGS = (("robots-1", 1, 1), (f"robots-{ROBOTS}", ROBOTS, 1), (f"robots-1-x{ROBOTS}", 1, ROBOTS))
#: Robots each trained network drives greedily: alone, and among as many as the shared setting.
COUNTS = (1, ROBOTS)
#: Last epochs whose training episodes summary.md reports.
TAIL = 20
#: Greedy episodes' outcomes counted per seed.
OUTCOMES = ("episodes", "successes", "robot_collisions", "other_collisions", "timeouts")


@dataclass
class Args(_args.Common):
    """Settings; every field is also a command-line flag."""

    seeds: int = 10
    """Seeds per setting (report seeds from 200)."""
    epochs: int = 100
    """Epochs per run."""
    steps_per_epoch: int = 1000
    """World steps per epoch (every robot acts once per step)."""
    episodes: int = 50
    """Greedy episodes each robot ends per room and seed."""
    out: str = "results/multi_goal"
    """Output folder."""


def parse_args(argv: list[str] | None = None) -> Args:
    """Args from the command line: one ``--flag`` per field."""
    description = __doc__.split("\n\n")[0]
    return _args.parse(Args, argv, "python -m rlnn.experiments.multi_goal", description, ("seeds", "epochs", "steps_per_epoch", "episodes"))[0]


def config(args: Args, robots: int, seed: int, steps: int = 1) -> dict[str, Any]:
    """A run's config: the goal task with sampled starts and goals in the rooms, RLNN defaults;
    ``steps`` times ``args.steps_per_epoch`` world steps per epoch."""
    return {
        "seed": seed,
        "map": ROOMS[0],
        "epoch_maps": list(ROOMS),
        "epochs": args.epochs,
        "steps_per_epoch": args.steps_per_epoch * steps,
        "checkpoint_every": 0,
        "env": {"robots": robots},
        "task": {"kind": "goal", "start": {"sample": True}, "goal": {"sample": True}},
    }


def train_one(args: Args, out: Path, setting: tuple[str, int, int], seed: int) -> rlnn.Run:
    """One run, or the finished run already in its folder."""
    name, robots, steps = setting
    folder = out / "runs" / f"{name}-{seed}"
    settings = config(args, robots, seed, steps)
    if _runs.finished_as(folder, settings):
        return rlnn.Run.load(folder)
    return rlnn.train(settings, out=folder, overwrite=True, progress=False)


def train_all(args: Args, out: Path) -> dict[str, list[rlnn.Run]]:
    """Every setting's runs, seed order; rlnn.train releases the GIL, so threads suffice."""
    seeds = range(FIRST_SEED, FIRST_SEED + args.seeds)
    # The slowest (most robot steps) first, so the pool does not end on one long run.
    jobs = [(s, seed) for s in sorted(SETTINGS, key=lambda s: -s[1] * s[2]) for seed in seeds]
    workers = args.workers or len(os.sched_getaffinity(0))
    results: dict[str, dict[int, rlnn.Run]] = {s[0]: {} for s in SETTINGS}
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(train_one, args, out, s, seed): (s, seed) for s, seed in jobs}
        for done, future in enumerate(futures, 1):
            s, seed = futures[future]
            results[s[0]][seed] = future.result()
            if not args.quiet:
                print(f"[{done}/{len(jobs)}] {s[0]} seed {seed}", file=sys.stderr, flush=True)
    return {name: [runs[s] for s in sorted(runs)] for name, runs in results.items()}


def evaluate(run: rlnn.Run, room: str, episodes: int, robots: int) -> dict[str, int]:
    """The run's network driving ``robots`` robots greedily in ``room`` (with the run's env and
    task) until each robot has ended ``episodes`` episodes: the outcomes of those episodes,
    summed over the robots."""
    seed = int(run.config["seed"])
    env = {**run.config["env"], "robots": robots}
    swarm = rlnn.Swarm(room, robots, env, seed, run.config["task"])
    obs = swarm.reset(seed)
    ended = np.zeros(robots, dtype=np.int64)
    counts = dict.fromkeys(OUTCOMES, 0)
    while ended.min() < episodes:
        actions = np.array([int(run.model.act(o)) for o in obs], dtype=np.int64)
        obs, _, collided, info = swarm.step(actions)
        for k in np.flatnonzero(info["terminated"] | info["truncated"]):
            if ended[k] < episodes:
                ended[k] += 1
                counts["episodes"] += 1
                if info["is_success"][k]:
                    counts["successes"] += 1
                elif collided[k]:
                    counts["robot_collisions" if info["robot_collision"][k] else "other_collisions"] += 1
                else:
                    counts["timeouts"] += 1
            obs[k] = swarm.restart_episode(int(k))
    return counts


Greedy = dict[tuple[str, str, int], list[dict[str, int]]]


def evaluate_all(results: dict[str, list[rlnn.Run]], args: Args) -> Greedy:
    """Each (room, setting, robots driven)'s greedy outcomes, one dict per seed."""
    return {
        (room, name, n): [evaluate(run, room, args.episodes, n) for run in runs] for room in ROOMS for name, runs in results.items() for n in COUNTS
    }


def per_episode(outcomes: list[dict[str, int]], key: str) -> npt.NDArray[np.float64]:
    """One value per seed: the ``key`` outcomes per ended episode."""
    return np.array([o[key] / o["episodes"] for o in outcomes], dtype=np.float64)


def training_tail(run: rlnn.Run) -> dict[str, float]:
    """The run's training episodes of its last ``TAIL`` epochs: success rate, SPL and
    robot-robot collisions per episode over every robot, and the lowest and highest robot's
    success rate (``robots.csv``'s per-robot columns; one robot's own for a lone robot)."""
    assert run.dir is not None
    several = int(run.config["env"].get("robots", 1)) > 1
    table = np.genfromtxt(run.dir / ("robots.csv" if several else "metrics.csv"), delimiter=",", names=True)
    table = np.atleast_1d(table)
    tail = table[table["epoch"] > run.epochs - TAIL]
    robot_ids = tail["robot"] if several else np.zeros(len(tail))
    episodes = float(tail["episodes"].sum()) or 1.0
    robot_hits = float(tail["robot_collisions"].sum()) if several else 0.0
    rates = []
    for k in np.unique(robot_ids):
        mine = tail[robot_ids == k]
        rates.append(float(mine["successes"].sum()) / max(float(mine["episodes"].sum()), 1.0))
    return {
        "success": float(tail["successes"].sum()) / episodes,
        "spl": float((tail["spl"] * tail["episodes"]).sum()) / episodes,
        "robot_collisions": robot_hits / episodes,
        "lowest": min(rates),
        "highest": max(rates),
    }


def label(setting: str) -> str:
    """A setting's row label in summary.md."""
    _, robots, steps = next(s for s in SETTINGS if s[0] == setting)
    if robots > 1:
        return f"{robots} robots, one shared network"
    return "1 robot" if steps == 1 else f"1 robot, {steps}x the steps"


def summary(results: dict[str, list[rlnn.Run]], greedy: Greedy, args: Args, wall: float) -> str:
    """The greedy outcomes per room and setting, P(shared better), and the training tails."""
    last = FIRST_SEED + args.seeds - 1
    lines = [
        "# Four robots with goals, one shared network (issue 34, section 5)",
        "",
        f"`python -m rlnn.experiments.multi_goal --seeds {args.seeds} --epochs {args.epochs} --steps-per-epoch {args.steps_per_epoch} "
        f"--episodes {args.episodes}` (rooms {', '.join(f'`{r}`' for r in ROOMS)}, seeds {FIRST_SEED}-{last}; {wall:.0f} s of wall time).",
        "",
        f"A run trains {args.epochs} epochs of {args.steps_per_epoch} world steps, {args.epochs * args.steps_per_epoch} steps per robot "
        f"(`1 robot, {ROBOTS}x the steps`: epochs of {ROBOTS * args.steps_per_epoch}, as many transitions as {ROBOTS} robots make). "
        f"Greedy: each trained network drives 1 robot, then {ROBOTS} robots, in each room; each robot's first {args.episodes} episodes "
        "count; per seed the share of episodes that reached the goal, ended on a robot or on anything else, or timed out. "
        "Across seeds: mean [95% bootstrap interval].",
        "",
        "| room | trained as | driving | success | robot-robot collisions / episode | other collisions / episode | timeouts / episode |",
        "|---|---|---|---|---|---|---|",
    ]
    for (room, name, n), outcomes in greedy.items():
        cells = [stats.interval(per_episode(outcomes, key), "mean") for key in ("successes", "robot_collisions", "other_collisions", "timeouts")]
        lines.append(f"| {room} | {label(name)} | {n} | " + " | ".join(str(c) for c in cells) + " |")
    alone, shared, more = (s[0] for s in SETTINGS)
    lines += [
        "",
        f"P(shared better): the probability that a seed's shared network driving {ROBOTS} robots reaches goals more often than "
        f"a lone robot trained for the same steps and driving itself alone, and than the networks trained alone driving {ROBOTS} robots.",
        "",
        f"| room | against 1 robot alone | against the 1-robot network driving {ROBOTS} | "
        f"against the {ROBOTS}x-steps network driving {ROBOTS} |",
        "|---|---|---|---|",
    ]
    for room in ROOMS:
        ours = per_episode(greedy[(room, shared, ROBOTS)], "successes")
        others = [(alone, 1), (alone, ROBOTS), (more, ROBOTS)]
        cells = [stats.probability_of_improvement(ours, per_episode(greedy[(room, name, n)], "successes")) for name, n in others]
        lines.append(f"| {room} | " + " | ".join(str(c) for c in cells) + " |")
    tail = min(TAIL, args.epochs)
    lines += [
        "",
        f"Training episodes of the last {tail} epochs (both rooms, with exploration), per run; across runs: mean [95% bootstrap interval]. "
        f"`lowest robot` and `highest robot`: the success rates of the run's least and most successful robot (robots.csv).",
        "",
        "| setting | success | SPL | robot-robot collisions / episode | lowest robot | highest robot |",
        "|---|---|---|---|---|---|",
    ]
    for name, runs in results.items():
        tails = [training_tail(r) for r in runs]
        cells = [stats.interval(np.array([t[key] for t in tails]), "mean") for key in ("success", "spl", "robot_collisions", "lowest", "highest")]
        lines.append(f"| {label(name)} | " + " | ".join(str(c) for c in cells) + " |")
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    out, results, wall = _args.trained(train_all, args)
    greedy = evaluate_all(results, args)
    return _args.finish(out, [], summary(results, greedy, args, wall), args.quiet)


if __name__ == "__main__":
    sys.exit(main())
