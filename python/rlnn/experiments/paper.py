"""Reproduce the simulation section (4.2) of "Reinforcement learning neural network to the problem
of autonomous mobile robot obstacle avoidance": RLNN and tabular ("normal") Q-learning on the
built-in ``paper`` map, several seeds in parallel, then Figures 7 and 8 and the numbers.

    python -m rlnn.experiments.paper [--seeds K] [--epochs N] [--out DIR]

Writes to ``DIR`` (default ``results/paper/``):

- ``fig7a_early_trajectories.png``: the longest collision-free trajectory of each of the first
  13 epochs (RLNN, seed 0), collisions marked;
- ``fig7b_trained_trajectory.png``: the whole last epoch after learning (RLNN, seed 0);
- ``fig8a_collisions.png``, ``fig8b_reward.png``: collisions and reward per epoch, normal RL
  vs RLNN, mean over seeds with a min-max band;
- ``fig_coverage.png``: the share of the free map visited per epoch;
- ``trained.gif``: the trained robot for a few hundred steps, sensor rays drawn;
- ``summary.md``: the measured numbers beside the paper's claims;
- ``compare.csv``: every epoch of every run; ``runs/<algo>-seed<k>/``: each run's folder.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

import rlnn
from rlnn.experiments import _args, plotting

ALGOS = ("rlnn", "tabular")


@dataclass
class Args:
    """Settings of the reproduction; every field is also a command-line flag."""

    seeds: int = 5
    """Seeds per learner (0 .. seeds-1)."""
    epochs: int = 500
    """Epochs per run (paper 4.2: 500)."""
    steps_per_epoch: int = 1000
    """Steps per epoch (paper 4.2: 1000)."""
    out: str = "results/paper"
    """Output folder."""
    map: str = "paper"
    """A built-in map name or a map TOML file."""
    config: str | None = None
    """An experiment TOML whose settings replace the defaults (`rlnn config` lists them)."""
    workers: int = 0
    """Runs trained at once (threads; the core releases the GIL); 0: one per CPU core."""
    smooth: int = 10
    """Moving-average window of the Figure 8 curves, in epochs (1: raw)."""
    gif_steps: int = 300
    """Steps shown in trained.gif (0: no animation)."""
    quiet: bool = False
    """No progress output."""


def parse_args(argv: list[str] | None = None) -> Args:
    """Args from the command line: one ``--flag`` per field, defaults as above."""
    args, parser = _args.parse(Args, argv, "python -m rlnn.experiments.paper", __doc__.split("\n\n")[0])
    if args.seeds < 1 or args.epochs < 1 or args.steps_per_epoch < 1:
        parser.error("--seeds, --epochs and --steps-per-epoch must be at least 1")
    return args


class Progress:
    """Progress over all runs: a line per finished run, and about every two seconds the state of
    the slowest run and the overall count."""

    def __init__(self, runs: int, epochs: int, quiet: bool) -> None:
        self.total = runs * epochs
        self.done: dict[str, int] = {}
        self.finished = 0
        self.runs = runs
        self.quiet = quiet
        self.lock = threading.Lock()
        self.started = time.monotonic()
        self.last = 0.0

    def callback(self, name: str):  # type: ignore[no-untyped-def]
        def report(r: dict[str, Any]) -> None:
            with self.lock:
                self.done[name] = r["epoch"]
                now = time.monotonic()
                if self.quiet or now - self.last < 2.0:
                    return
                self.last = now
                share = sum(self.done.values()) / self.total
                eta = (now - self.started) * (1 - share) / max(share, 1e-9)
                print(
                    f"[{100 * share:5.1f}% of {self.runs} runs, ETA {eta:5.0f} s] {name}: epoch {r['epoch']}/{r['epochs']}"
                    f"  collisions {r['collisions']}  reward {r['reward']:.2f}",
                    file=sys.stderr,
                    flush=True,
                )

        return report

    def run_done(self, name: str, run: rlnn.Run) -> None:
        with self.lock:
            self.finished += 1
            if not self.quiet:
                s = run.summary
                print(
                    f"[{self.finished}/{self.runs} runs done] {name}: {s['wall_seconds']:.2f} s, last "
                    f"{s['last_50']['epochs']} epochs {s['last_50']['collisions']:.2f} collisions, "
                    f"{s['last_50']['reward']:.2f} reward per epoch",
                    file=sys.stderr,
                    flush=True,
                )


def train_all(args: Args, out: Path) -> dict[tuple[str, int], rlnn.Run]:
    """Every (learner, seed) run, trained at once on the core's sweep engine (``rlnn.compare``)
    into ``out/runs/<algo>-seed<k>/``, with ``out/runs/compare.csv``."""
    progress = Progress(len(ALGOS) * args.seeds, args.epochs, args.quiet)
    reporters: dict[str, Any] = {}

    def report(r: dict[str, Any]) -> None:
        name = r["trial"]
        if name not in reporters:
            reporters[name] = progress.callback(name)
        reporters[name](r)

    runs = rlnn.compare(
        args.config,
        out=out / "runs",
        algos=ALGOS,  # type: ignore[arg-type]
        seeds=args.seeds,
        map=args.map,
        epochs=args.epochs,
        steps_per_epoch=args.steps_per_epoch,
        checkpoint_every=0,
        overwrite=True,
        workers=args.workers or None,
        progress=report,
    )
    for run in runs:
        progress.run_done(f"{run.config['algo']}-seed{run.config['seed']}", run)
    return {(run.config["algo"], run.config["seed"]): run for run in runs}


def series(runs: dict[tuple[str, int], rlnn.Run], column: str) -> dict[str, np.ndarray]:
    """``column`` per learner as a (seeds, epochs) array."""
    return {algo: np.stack([r.metrics[column] for (a, _), r in sorted(runs.items()) if a == algo]) for algo in ALGOS}


def figure_7(run: rlnn.Run, map: rlnn.Map, out: Path) -> list[Path]:
    """Figure 7: early longest trajectories (a) and the trained robot's last epoch (b)."""
    env_cfg = run.config["env"]
    radius = env_cfg["robot"]["diameter"] / 2
    reach = env_cfg["sensors"]["range"]
    written = []
    longest = sorted((t for t in run.trajectories if t.kind == "longest"), key=lambda t: t.epoch)
    fig = plotting.new_figure(6.0, 6.4)
    ax = fig.add_subplot()
    plotting.draw_map(ax, map, robot_radius=radius, sensor_range=reach)
    shades = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.9, max(len(longest), 1)))
    for t, colour in zip(longest, shades):
        plotting.draw_trajectory(ax, t.x, t.y, t.collision, colour=colour, robot_radius=radius, footprints=0, label=f"epoch {t.epoch}")
    ax.set_title(
        f"Fig. 7(a): longest collision-free trajectory in each of the first {len(longest)} epochs\n"
        f"(RLNN, seed {run.config['seed']}; black dots: the collisions that ended them)",
        fontsize=9,
    )
    ax.legend(fontsize=6, ncol=2, loc="upper right", framealpha=0.8)
    written.append(plotting.save(fig, out / "fig7a_early_trajectories.png"))

    full = [t for t in run.trajectories if t.kind == "full"]
    last = max(full, key=lambda t: t.epoch)
    fig = plotting.new_figure(6.0, 6.4)
    ax = fig.add_subplot()
    plotting.draw_map(ax, map, robot_radius=radius, sensor_range=reach)
    plotting.draw_trajectory(ax, last.x, last.y, last.collision, colour=plotting.COLOURS["rlnn"], robot_radius=radius, footprints=5)
    hits = int(np.count_nonzero(last.collision))
    ax.set_title(
        f"Fig. 7(b): the whole epoch {last.epoch} after learning (RLNN, seed {run.config['seed']}):\n"
        f"{len(last) - hits - 1} steps, {hits} collisions; circles: the robot's footprint",
        fontsize=9,
    )
    written.append(plotting.save(fig, out / "fig7b_trained_trajectory.png"))
    return written


def figure_8(runs: dict[tuple[str, int], rlnn.Run], args: Args, out: Path) -> list[Path]:
    """Figure 8 (a, b) and the coverage figure."""
    spec = [
        ("collisions", "collisions per epoch", "Fig. 8(a): collisions with walls and obstacles", "fig8a_collisions.png"),
        ("reward", "total reward per epoch", "Fig. 8(b): total reward", "fig8b_reward.png"),
        ("coverage", "share of the free map visited", "Coverage per epoch", "fig_coverage.png"),
    ]
    written = []
    for column, ylabel, title, name in spec:
        fig = plotting.curve_figure(series(runs, column), ylabel=ylabel, title=title, window=args.smooth, steps_per_epoch=args.steps_per_epoch)
        written.append(plotting.save(fig, out / name))
    return written


def animation(run: rlnn.Run, args: Args, out: Path) -> Path | None:
    """The trained robot acting greedily from its start pose, sensor rays drawn."""
    if args.gif_steps <= 0:
        return None
    from rlnn.envs.rendering import Renderer

    env_cfg = run.config["env"]
    env = rlnn.Env(map=args.map, config=env_cfg, seed=0)
    renderer = Renderer(env.map, env.robot_radius, env_cfg["sensors"]["angles_deg"], env_cfg["sensors"]["range"], width=360)
    obs = env.reset(seed=0)
    trail: list[tuple[float, float]] = []
    frames = []
    for step in range(args.gif_steps):
        obs, _, collided, info = env.step(int(run.model.act(obs)))
        x, y, _ = env.pose
        trail = [] if collided else [*trail[-150:], (x, y)]
        if step % 2 == 0:
            renderer.draw(env.pose, env.sensor_distances(), trail)
            frames.append(renderer.rgb())
    renderer.close()
    return plotting.animate(frames, out / "trained.gif", fps=15)


def learning_epoch(collisions: np.ndarray, window: int = 10) -> int | None:
    """First epoch from which the ``window``-epoch mean collision count stays below 1."""
    avg = plotting.moving_average(collisions, window)
    below = avg < 1.0
    for i in range(len(avg)):
        if below[i:].all():
            return i + 1
    return None


def summary(runs: dict[tuple[str, int], rlnn.Run], args: Args, wall: float) -> str:
    """``summary.md``: measured numbers beside the paper's claims."""
    rows = []
    stats: dict[str, dict[str, Any]] = {}
    for algo in ALGOS:
        mine = [r for (a, _), r in sorted(runs.items()) if a == algo]
        first = {k: np.mean([r.summary["first_10"][k] for r in mine]) for k in ("collisions", "reward", "coverage")}
        last = {k: np.array([r.summary["last_50"][k] for r in mine]) for k in ("collisions", "reward", "coverage")}
        learned = [learning_epoch(r.metrics["collisions"]) for r in mine]
        walls = np.array([r.summary["wall_seconds"] for r in mine])
        stats[algo] = dict(first=first, last=last, learned=learned, walls=walls)
        rows.append(
            f"| {plotting.LABELS[algo]} | {first['collisions']:.2f} | {first['reward']:.2f} | {100 * first['coverage']:.1f}% "
            f"| {last['collisions'].mean():.3f} ({last['collisions'].min():.2f} to {last['collisions'].max():.2f}) "
            f"| {last['reward'].mean():.2f} ({last['reward'].min():.2f} to {last['reward'].max():.2f}) "
            f"| {100 * last['coverage'].mean():.1f}% | {', '.join('-' if e is None else str(e) for e in learned)} "
            f"| {walls.mean():.2f} |"
        )
    n50 = min(50, args.epochs)
    r, t = stats["rlnn"], stats["tabular"]
    no_collisions = r["last"]["collisions"].mean()
    better_reward = r["last"]["reward"].mean() - t["last"]["reward"].mean()
    faster = [e for e in r["learned"] if e is not None], [e for e in t["learned"] if e is not None]
    lines = [
        "# Paper reproduction: measured results",
        "",
        f"Command: `python -m rlnn.experiments.paper --seeds {args.seeds} --epochs {args.epochs} "
        f"--steps-per-epoch {args.steps_per_epoch} --map {args.map}`"
        + (f" --config {args.config}" if args.config else "")
        + f"; rlnn {rlnn.__version__}; {os.cpu_count()} CPU cores; all runs took {wall:.1f} s of wall time.",
        "",
        f"Means over {args.seeds} seeds. First 10 and last {n50} epochs, per epoch of {args.steps_per_epoch} steps; "
        "in brackets the range over seeds. *Learned by epoch*: for each seed, the first epoch from which the "
        "10-epoch mean of collisions stays below 1.",
        "",
        f"| learner | collisions, first 10 | reward, first 10 | coverage, first 10 | collisions, last {n50} | reward, last {n50} | coverage, last {n50} | learned by epoch | seconds per run |",
        "|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "## The paper's claims beside the measurements",
        "",
        f"- *\"At last, the robot could move in the environment without undergoing any collision\"* (4.2): RLNN's last "
        f"{n50} epochs average {no_collisions:.3f} collisions per epoch "
        f"({'met' if no_collisions <= 0.1 else 'not met'} at the 0.1 threshold).",
        f"- *\"reinforcement learning neural network is better than the algorithm that adopts the normal reinforcement "
        f"learning\"* (4.2, Figure 8): RLNN's last-{n50}-epoch reward is {better_reward:+.2f} per epoch against "
        f"tabular Q-learning ({'better' if better_reward > 0 else 'not better'}); collisions "
        f"{r['last']['collisions'].mean():.3f} vs {t['last']['collisions'].mean():.3f}. Epochs until learned: "
        f"RLNN {np.mean(faster[0]) if faster[0] else float('nan'):.0f}, tabular {np.mean(faster[1]) if faster[1] else float('nan'):.0f} (mean over seeds that got there).",
        f"- Coverage tells wandering from circling: RLNN's last-{n50}-epoch coverage is "
        f"{100 * r['last']['coverage'].mean():.1f}% of the free map, tabular's {100 * t['last']['coverage'].mean():.1f}%. "
        "The paper's reward (eq. 5) pays every forward move the same, so a policy that circles in open space earns "
        "the most; nothing in it asks the robot to explore.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    runs = train_all(args, out)
    wall = time.monotonic() - started
    map = rlnn.load_map(args.map)
    written = figure_7(runs[("rlnn", 0)], map, out)
    written += figure_8(runs, args, out)
    gif = animation(runs[("rlnn", 0)], args, out)
    if gif:
        written.append(gif)
    (out / "runs" / "compare.csv").replace(out / "compare.csv")
    (out / "summary.md").write_text(summary(runs, args, wall))
    written += [out / "compare.csv", out / "summary.md"]
    if not args.quiet:
        print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
        print((out / "summary.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
