"""Beyond the paper: several robots learning in one world (issue 16).

    python -m rlnn.experiments.multi [--seeds K] [--epochs N] [--out DIR]

Trains the RLNN on the built-in ``swarm`` hall (10 x 10 m, five obstacles, eight starts) with
1, 2, 4 and 8 robots, each robot an obstacle that moves for the others. With several robots
it trains both ways: one network and replay buffer fed by every robot (``learners="shared"``,
parameter sharing) and one learner per robot (``"independent"``). Seeds are the report seeds
100 .. 100+K-1: no default was tuned on them. Writes to ``DIR`` (default ``results/multi/``):

- ``fig_multi.png``: collisions per robot per epoch against epochs, one curve per robot count
  (solid: shared, dashed: independent), mean over seeds with 95% bootstrap bands;
- ``swarm.gif``: the first seed's trained 4-robot shared network driving all four robots
  greedily;
- ``summary.md``: per robot count and learners, the first 20 and last 50 epochs' collisions
  per robot per epoch and the robot-robot share (IQM over seeds with 95% bootstrap intervals),
  and the probability that sharing beats independent learners;
- ``runs/<learners>-<N>-<seed>/``: every run's folder.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

import rlnn
from rlnn import stats
from rlnn.experiments import _args, _runs, plotting

#: The first report seed (docs/RESULTS.md: defaults were chosen on seeds 0-31).
FIRST_SEED = 100
#: Robot counts of the figure.
COUNTS = (1, 2, 4, 8)
#: Epochs at the start and at the end over which a run's outcome is averaged.
HEAD, TAIL = 20, 50
MAP = "swarm"


@dataclass
class Args(_args.Common):
    """Settings; every field is also a command-line flag."""

    seeds: int = 6
    """Seeds per robot count and learners (report seeds from 100)."""
    epochs: int = 120
    """Epochs per run."""
    steps_per_epoch: int = 1000
    """World steps per epoch (every robot acts once per step)."""
    gif_steps: int = 400
    """Greedy steps in swarm.gif (0: no GIF)."""
    smooth: int = 10
    """Epochs of the curves' moving average."""
    out: str = "results/multi"
    """Output folder."""


def parse_args(argv: list[str] | None = None) -> Args:
    """Args from the command line: one ``--flag`` per field."""
    return _args.parse(Args, argv, "python -m rlnn.experiments.multi", __doc__.split("\n\n")[0], ("seeds", "epochs", "steps_per_epoch"))[0]


def settings() -> list[tuple[str, int]]:
    """(learners, robots) of every curve: one robot once, several both ways."""
    return [("shared", n) for n in COUNTS] + [("independent", n) for n in COUNTS if n > 1]


def train_one(args: Args, out: Path, learners: str, robots: int, seed: int) -> rlnn.Run:
    """One run, or the finished run already in its folder."""
    folder = out / "runs" / f"{learners}-{robots}-{seed}"
    if _runs.finished_as(
        folder, None, map=MAP, robots=robots, learners=learners, epochs=args.epochs,
        steps_per_epoch=args.steps_per_epoch, seed=seed,
    ):
        return rlnn.Run.load(folder)
    return rlnn.train(
        map=MAP, robots=robots, learners=learners,  # type: ignore[arg-type]
        epochs=args.epochs, steps_per_epoch=args.steps_per_epoch, seed=seed,
        out=folder, overwrite=True, progress=False,
    )


def train_all(args: Args, out: Path) -> dict[tuple[str, int], list[rlnn.Run]]:
    """Every setting's runs, seed order; rlnn.train releases the GIL, so threads suffice."""
    jobs = [(s, seed) for s in settings() for seed in range(FIRST_SEED, FIRST_SEED + args.seeds)]
    # The slowest (most robots) first, so the pool does not end on one long run.
    jobs.sort(key=lambda j: -j[0][1])
    workers = args.workers or len(os.sched_getaffinity(0))
    results: dict[tuple[str, int], dict[int, rlnn.Run]] = {s: {} for s in settings()}
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(train_one, args, out, s[0], s[1], seed): (s, seed) for s, seed in jobs}
        for done, future in enumerate(futures, 1):
            s, seed = futures[future]
            results[s][seed] = future.result()
            if not args.quiet:
                print(f"[{done}/{len(jobs)}] {s[0]} {s[1]} robots seed {seed}", file=sys.stderr, flush=True)
    return {s: [runs[k] for k in sorted(runs)] for s, runs in results.items()}


def per_robot(runs: list[rlnn.Run], column: str) -> npt.NDArray[np.float64]:
    """(seeds, epochs) of ``column`` per robot: the run's summed column over its robot count."""
    return np.stack([np.asarray(r.metrics[column], dtype=np.float64) / r.config["env"].get("robots", 1) for r in runs])


def robot_share(run: rlnn.Run, last: int) -> float:
    """The share of robot-robot collisions among the collisions of the last ``last`` epochs."""
    if "robot_collisions" not in run.metrics:
        return 0.0
    total = float(np.sum(run.metrics["collisions"][-last:]))
    return float(np.sum(run.metrics["robot_collisions"][-last:])) / total if total else 0.0


def figure(results: dict[tuple[str, int], list[rlnn.Run]], args: Args, out: Path) -> Path:
    """Collisions per robot per epoch against epochs, a curve per robot count and learners."""
    fig = plotting.new_figure(7.0, 4.4)
    ax = fig.subplots()
    colours = dict(zip(COUNTS, ("#444444", "#1f77b4", "#2ca02c", "#d62728")))
    for (learners, robots), runs in results.items():
        values = np.stack([plotting.moving_average(v, args.smooth) for v in per_robot(runs, "collisions")])
        epochs = np.arange(1, values.shape[1] + 1)
        style = "-" if learners == "shared" else "--"
        if len(values) > 1:
            mean, low, high = stats.band(values)
            ax.fill_between(epochs, low, high, color=colours[robots], alpha=0.12, linewidth=0)
        else:
            mean = values[0]
        label = f"{robots} robot{'s' if robots > 1 else ''}" + (f", {learners}" if robots > 1 else "")
        ax.plot(epochs, mean, style, color=colours[robots], linewidth=1.3, label=label)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel(f"epoch ({args.steps_per_epoch} world steps)")
    ax.set_ylabel("collisions per robot per epoch")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(
        f"RLNN robots sharing the swarm hall: mean of {args.seeds} seeds, {args.smooth}-epoch moving average, "
        "band: 95% bootstrap interval",
        fontsize=8,
    )
    return plotting.save(fig, out / "fig_multi.png")


def animation(run: rlnn.Run, args: Args, out: Path) -> Path | None:
    """The trained shared network driving every robot of its run greedily (sensor noise seed 0)."""
    if args.gif_steps <= 0:
        return None
    from rlnn.envs.rendering import Renderer

    env_cfg = run.config["env"]
    swarm = rlnn.Swarm(map=MAP, robots=env_cfg["robots"], config=env_cfg, seed=0)
    renderer = Renderer(swarm.map, swarm.robot_radius, swarm.sensor_angles_deg, swarm.sensor_reach, width=480)
    obs = swarm.reset(seed=0)
    trails: list[list[tuple[float, float]]] = [[] for _ in range(swarm.robots)]
    frames = []
    for step in range(args.gif_steps):
        actions = np.array([int(run.model.act(o)) for o in obs])
        obs, _, collided, _ = swarm.step(actions)
        for k, (x, y, _) in enumerate(swarm.pose):
            trails[k] = [] if collided[k] else [*trails[k][-120:], (float(x), float(y))]
        if step % 2 == 0:
            distances = [swarm.sensor_distances(k) for k in range(swarm.robots)]
            renderer.draw_robots(swarm.pose, distances, trails, swarm.mover_positions() - swarm.mover_origins)
            frames.append(renderer.rgb())
    renderer.close()
    return plotting.animate(frames, out / "swarm.gif", fps=15)


def summary(results: dict[tuple[str, int], list[rlnn.Run]], args: Args, wall: float) -> str:
    """Head and tail collisions per robot per epoch, robot-robot share, and P(shared better)."""
    head, tail = min(HEAD, args.epochs), min(TAIL, args.epochs)
    lines = [
        "# Several robots in one world",
        "",
        f"`python -m rlnn.experiments.multi --seeds {args.seeds} --epochs {args.epochs}` "
        f"(map `{MAP}`, seeds {FIRST_SEED}-{FIRST_SEED + args.seeds - 1}; {wall:.0f} s of wall time).",
        "",
        f"Per run: collisions per robot per epoch, the mean over its first {head} and its last {tail} epochs, "
        "and the share of robot-robot contacts among the last epochs' collisions. Across runs: IQM [95% bootstrap interval].",
        "",
        f"| robots | learners | first {head} epochs | last {tail} epochs | robot-robot share |",
        "|---|---|---|---|---|",
    ]
    tails: dict[tuple[str, int], npt.NDArray[np.float64]] = {}
    heads: dict[tuple[str, int], npt.NDArray[np.float64]] = {}
    for key, runs in results.items():
        curves = per_robot(runs, "collisions")
        heads[key], tails[key] = curves[:, :head].mean(axis=1), curves[:, -tail:].mean(axis=1)
        share = np.array([robot_share(r, tail) for r in runs])
        lines.append(
            f"| {key[1]} | {key[0]} | {stats.interval(heads[key])} | {stats.interval(tails[key])} | {stats.interval(share, 'mean')} |"
        )
    lines += [
        "",
        "P(shared better): the probability that a shared-network run has fewer collisions per robot than an independent one.",
        "",
        f"| robots | P(shared better), first {head} epochs | P(shared better), last {tail} epochs |",
        "|---|---|---|",
    ]
    for n in COUNTS[1:]:
        s, i = ("shared", n), ("independent", n)
        p_head = stats.probability_of_improvement(heads[s], heads[i], lower_is_better=True)
        p_tail = stats.probability_of_improvement(tails[s], tails[i], lower_is_better=True)
        lines.append(f"| {n} | {p_head} | {p_tail} |")
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    out, results, wall = _args.trained(train_all, args)
    written = [figure(results, args, out)]
    gif = animation(results[("shared", 4)][0], args, out)
    if gif is not None:
        written.append(gif)
    return _args.finish(out, written, summary(results, args, wall), args.quiet)


if __name__ == "__main__":
    sys.exit(main())
