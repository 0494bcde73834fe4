"""Reproduce the simulation section (4.2) of "Reinforcement learning neural network to the problem
of autonomous mobile robot obstacle avoidance": RLNN and tabular ("normal") Q-learning on the
built-in ``paper`` map, many seeds in parallel, then Figures 7 and 8 and the numbers with 95%
bootstrap intervals (``rlnn.stats``).

The normal RL of Figure 8 is a table of ``--normal-bins`` bins per reading (6, 1.7 million
states: the coarsest table at which the study in docs/RESULTS.md finds the paper's ordering,
the table too large to be visited enough in 500 epochs, as the paper argues a table cannot cope
with "the large number of state-action pairs"); the coarse table of ``--coarse-bins`` (3), which
learns as fast as the network, is drawn beside it. The seeds are ``--first-seed`` on (100: apart
from the tuning seeds 0 to 31 the defaults were chosen on).

    python -m rlnn.experiments.paper [--seeds K] [--epochs N] [--out DIR]

Writes to ``DIR`` (default ``results/paper/``):

- ``fig7a_early_trajectories.png``: the longest collision-free trajectory of each of the first
  13 epochs, collisions marked, and
- ``fig7b_trained_trajectory.png``: the whole last epoch after learning, both of the RLNN seed
  whose last-50-epoch coverage is the median of the seeds (the lower middle one for an even
  count: a rule fixed in advance, not a seed picked by eye);
- ``fig8a_collisions.png``, ``fig8b_reward.png``: collisions and reward per epoch, normal RL
  vs RLNN, the mean over seeds with its 95% bootstrap band;
- ``fig_coverage.png``: the share of the free map visited per epoch;
- ``trained.gif``: the trained robot for a few hundred steps, sensor rays drawn;
- ``summary.md``: the measured numbers beside the paper's claims: per learner the mean and IQM
  of the last 50 epochs' collisions and reward with 95% intervals, the seeds that end clean,
  and the probability that an RLNN run beats a normal-RL run;
- ``compare.csv``: every epoch of every run of RLNN and the normal RL, ``runs/<algo>-seed<k>/``
  their folders; ``coarse/`` the same for the coarse table.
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
from rlnn import stats
from rlnn.experiments import _args, plotting
from rlnn.experiments.measures import RunOutcome



@dataclass
class Args(_args.Common):
    """Settings of the reproduction; every field is also a command-line flag."""

    seeds: int = 20
    """Seeds per learner (first_seed .. first_seed + seeds - 1)."""
    first_seed: int = 100
    """The first seed: 100 and on are apart from the tuning seeds 0 to 31."""
    normal_bins: int = 6
    """Bins per reading of Figure 8's normal RL (tabular.bins)."""
    coarse_bins: int = 3
    """Bins per reading of the coarse table drawn beside it; 0: none."""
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
    smooth: int = 10
    """Moving-average window of the Figure 8 curves, in epochs (1: raw)."""
    gif_steps: int = 300
    """Steps shown in trained.gif (0: no animation)."""


def parse_args(argv: list[str] | None = None) -> Args:
    """Args from the command line: one ``--flag`` per field, defaults as above."""
    args, parser = _args.parse(Args, argv, "python -m rlnn.experiments.paper", __doc__.split("\n\n")[0], ("seeds", "epochs", "steps_per_epoch"))
    if args.first_seed < 0 or args.normal_bins < 2 or args.coarse_bins in (1,) or args.coarse_bins < 0:
        parser.error("--first-seed must be >= 0, --normal-bins >= 2, --coarse-bins 0 or >= 2")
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


def seeds_of(args: Args) -> list[int]:
    """The seeds every learner is trained with."""
    return list(range(args.first_seed, args.first_seed + args.seeds))


def learners(args: Args) -> dict[str, tuple[str, int | None]]:
    """Each learner of the figures: its key, its algo and (for a table) its bins per reading."""
    out: dict[str, tuple[str, int | None]] = {"rlnn": ("rlnn", None), "tabular": ("tabular", args.normal_bins)}
    if args.coarse_bins:
        out["coarse"] = ("tabular", args.coarse_bins)
    return out


def label(key: str, args: Args) -> str:
    """A learner's legend label, in the paper's words, its table's resolution named."""
    algo, bins = learners(args)[key]
    if bins is None:
        return plotting.LABELS["rlnn"]
    name = "normal RL, table" if key == "tabular" else "coarse table"
    return f"{name} of {bins} bins per reading ({bins ** 8:,} states)"


def train_all(args: Args, out: Path) -> dict[str, list[rlnn.Run]]:
    """Every run, learner by learner, on the core's sweep engine (``rlnn.compare``): RLNN and
    the normal RL into ``out/runs/<algo>-seed<k>/`` with ``out/runs/compare.csv``, the coarse
    table into ``out/coarse/``."""
    seeds = seeds_of(args)
    groups: list[tuple[str, tuple[str, ...], int]] = [("runs", ("rlnn", "tabular"), args.normal_bins)]
    if args.coarse_bins:
        groups.append(("coarse", ("tabular",), args.coarse_bins))
    progress = Progress(sum(len(algos) for _, algos, _ in groups) * len(seeds), args.epochs, args.quiet)
    reporters: dict[str, Any] = {}
    by_learner: dict[str, list[rlnn.Run]] = {}
    for folder, algos, bins in groups:
        config = rlnn.resolve_config(args.config)
        config["tabular"]["bins"] = bins
        config["tabular"].pop("bin_edges", None)

        def report(r: dict[str, Any], folder: str = folder) -> None:
            name = f"{folder}/{r['trial']}"
            if name not in reporters:
                reporters[name] = progress.callback(name)
            reporters[name](r)

        runs = rlnn.compare(
            config,
            out=out / folder,
            algos=algos,  # type: ignore[arg-type]
            seeds=seeds,
            map=args.map,
            epochs=args.epochs,
            steps_per_epoch=args.steps_per_epoch,
            checkpoint_every=0,
            overwrite=True,
            workers=args.workers or None,
            progress=report,
        )
        for run in runs:
            key = "rlnn" if run.config["algo"] == "rlnn" else ("tabular" if folder == "runs" else "coarse")
            progress.run_done(f"{folder}/{run.config['algo']}-seed{run.config['seed']}", run)
            by_learner.setdefault(key, []).append(run)
    return by_learner


def series(runs: dict[str, list[rlnn.Run]], column: str) -> dict[str, np.ndarray]:
    """``column`` per learner as a (seeds, epochs) array."""
    return {key: np.stack([r.metrics[column] for r in group]) for key, group in runs.items()}


def median_coverage_run(runs: list[rlnn.Run]) -> rlnn.Run:
    """The run whose last-50-epoch coverage is the median of ``runs`` (the lower middle one for
    an even count; ties to the lower seed): Figure 7's run, chosen by a rule fixed in advance."""
    coverage = [float(np.mean(r.metrics["coverage"][-50:])) for r in runs]
    order = sorted(range(len(runs)), key=lambda i: (coverage[i], runs[i].config["seed"]))
    return runs[order[(len(runs) - 1) // 2]]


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
        f"(RLNN, seed {run.config['seed']}, the seed of median coverage; black dots: the collisions that ended them)",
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
        f"Fig. 7(b): the whole epoch {last.epoch} after learning (RLNN, seed {run.config['seed']}, median coverage):\n"
        f"{len(last) - hits - 1} steps, {hits} collisions; circles: the robot's footprint",
        fontsize=9,
    )
    written.append(plotting.save(fig, out / "fig7b_trained_trajectory.png"))
    return written


def figure_8(runs: dict[str, list[rlnn.Run]], args: Args, out: Path) -> list[Path]:
    """Figure 8 (a, b) and the coverage figure: means over seeds with 95% bootstrap bands."""
    spec = [
        ("collisions", "collisions per epoch", "Fig. 8(a): collisions with walls and obstacles", "fig8a_collisions.png"),
        ("reward", "total reward per epoch", "Fig. 8(b): total reward", "fig8b_reward.png"),
        ("coverage", "share of the free map visited", "Coverage per epoch", "fig_coverage.png"),
    ]
    labels = {key: label(key, args) for key in runs}
    written = []
    for column, ylabel, title, name in spec:
        fig = plotting.curve_figure(series(runs, column), ylabel=ylabel, title=title, window=args.smooth, steps_per_epoch=args.steps_per_epoch, labels=labels)
        written.append(plotting.save(fig, out / name))
    return written


def animation(run: rlnn.Run, args: Args, out: Path) -> Path | None:
    """The trained robot acting greedily from its start pose, sensor rays drawn."""
    if args.gif_steps <= 0:
        return None
    return plotting.greedy_gif(run, args.map, out / "trained.gif", steps=args.gif_steps, width=360)


def _interval(values: np.ndarray, statistic: str) -> str:
    return str(stats.interval(values, statistic)) if len(values) > 1 else f"{float(np.mean(values)):.3f}"  # type: ignore[arg-type]


def learner_row(key: str, group: list[rlnn.Run], args: Args) -> tuple[str, dict[str, Any]]:
    """A row of the summary table and the values the claims quote."""
    outcomes = [RunOutcome.of(r.metrics["collisions"], r.metrics["reward"], r.metrics["forward_share"]) for r in group]
    last = np.array([o.last50_collisions for o in outcomes])
    reward = np.array([o.last50_reward for o in outcomes])
    learned = [o.learned_by for o in outcomes]
    reached = [e for e in learned if e is not None]
    first = np.mean([r.summary["first_10"]["collisions"] for r in group])
    coverage = np.mean([r.summary["last_50"]["coverage"] for r in group])
    walls = np.mean([r.summary["wall_seconds"] for r in group])
    values = dict(
        last=last,
        reward=reward,
        clean=sum(o.clean for o in outcomes),
        collapsed=sum(o.collapsed for o in outcomes),
        spinning=sum(o.spinning for o in outcomes),
        learned_median=float(np.median(reached)) if reached else float("nan"),
        never=len(learned) - len(reached),
        coverage=coverage,
    )
    learned_text = "-" if not reached else f"{values['learned_median']:.0f}" + (f" ({values['never']} never)" if values["never"] else "")
    row = (
        f"| {label(key, args)} | {len(group)} | {first:.2f} | {values['clean']}/{len(group)} | {values['collapsed']} | {values['spinning']} "
        f"| {_interval(last, 'mean')} | {_interval(last, 'iqm')} | {_interval(reward, 'mean')} | {_interval(reward, 'iqm')} "
        f"| {learned_text} | {100 * coverage:.1f}% | {walls:.2f} |"
    )
    return row, values


def summary(runs: dict[str, list[rlnn.Run]], args: Args, wall: float) -> str:
    """``summary.md``: measured numbers, with intervals, beside the paper's claims."""
    rows, values = [], {}
    for key, group in runs.items():
        row, values[key] = learner_row(key, group, args)
        rows.append(row)
    n50 = min(50, args.epochs)
    r, t = values["rlnn"], values["tabular"]
    seeds = seeds_of(args)

    def improvement(other: str) -> str:
        o = values[other]
        if args.seeds < 2:
            return "(needs 2 seeds or more)"
        fewer = stats.probability_of_improvement(r["last"], o["last"], lower_is_better=True)
        more = stats.probability_of_improvement(r["reward"], o["reward"])
        return f"P(fewer collisions) {fewer}, P(more reward) {more}"

    command = (
        f"`python -m rlnn.experiments.paper --seeds {args.seeds} --first-seed {args.first_seed} --epochs {args.epochs} "
        f"--steps-per-epoch {args.steps_per_epoch} --map {args.map} --normal-bins {args.normal_bins} --coarse-bins {args.coarse_bins}`"
        + (f" --config {args.config}" if args.config else "")
    )
    lines = [
        "# Paper reproduction: measured results",
        "",
        f"Command: {command}; rlnn {rlnn.__version__}; {os.cpu_count()} CPU cores; all runs took {wall:.1f} s of wall time.",
        "",
        f"Seeds {seeds[0]} to {seeds[-1]}, per epoch of {args.steps_per_epoch} steps. Intervals: 95% percentile bootstrap "
        f"over seeds (`rlnn.stats`, {stats.RESAMPLES:,} resamples). *Clean*: no collision in the last {n50} epochs. "
        "*Collapsed*: after 10 epochs without a collision, a later 10 epochs averaging one or more. *Spinning*: fewer than "
        f"half of the last {n50} epochs' steps move forward (the robot turns in place). *Learned by*: "
        "the first epoch from which the 10-epoch mean of collisions stays below 1 (median over seeds; seeds that never "
        "got there counted apart). IQM: the mean of the middle half of the seeds.",
        "",
        f"| learner | seeds | collisions, first 10 | clean | collapsed | spinning | collisions, last {n50}: mean | IQM "
        f"| reward, last {n50}: mean | IQM | learned by | coverage, last {n50} | seconds per run |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "## The paper's claims beside the measurements",
        "",
        f"- *\"At last, the robot could move in the environment without undergoing any collision\"* (4.2): "
        f"{r['clean']} of {args.seeds} RLNN seeds end without a collision over their last {n50} epochs; the mean is "
        f"{float(r['last'].mean()):.3f} collisions per epoch; {r['spinning']} of the {args.seeds} seeds avoid collisions by turning in place.",
        f"- *\"reinforcement learning neural network is better than the algorithm that adopts the normal reinforcement "
        f"learning\"* (4.2, Figure 8), against the {label('tabular', args)}: {improvement('tabular')} "
        f"(the probability that an RLNN seed's last {n50} epochs beat a normal-RL seed's; 0.5 is a tie). "
        f"Learned by epoch (median): RLNN {r['learned_median']:.0f}, normal RL {t['learned_median']:.0f}.",
    ]
    if "coarse" in values:
        c = values["coarse"]
        lines.append(
            f"- Against the {label('coarse', args)}: {improvement('coarse')}; learned by epoch {c['learned_median']:.0f}. "
            "A table this coarse is visited often enough to learn as fast as the network: the paper's ordering holds "
            "against a table of the resolution its argument assumes, not against every table (docs/RESULTS.md)."
        )
    lines += [
        f"- Coverage tells wandering from circling: RLNN's last-{n50}-epoch coverage is {100 * r['coverage']:.1f}% of the "
        f"free map, the normal RL's {100 * t['coverage']:.1f}%.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    out, runs, wall = _args.trained(train_all, args)
    map = rlnn.load_map(args.map)
    shown = median_coverage_run(runs["rlnn"])
    written = figure_7(shown, map, out)
    written += figure_8(runs, args, out)
    gif = animation(shown, args, out)
    if gif:
        written.append(gif)
    (out / "runs" / "compare.csv").replace(out / "compare.csv")
    written.append(out / "compare.csv")
    return _args.finish(out, written, summary(runs, args, wall), args.quiet)


if __name__ == "__main__":
    sys.exit(main())
