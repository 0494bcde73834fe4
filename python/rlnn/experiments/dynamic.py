"""Beyond the paper: learning among moving obstacles (issue 15).

    python -m rlnn.experiments.dynamic [--seeds K] [--epochs N] [--out DIR]

Trains both learners (the paper's RLNN and the tabular baseline) for ``N`` epochs of 1000 steps
on three worlds: the built-in ``warehouse`` (racks, two forklifts on routes, two bouncing carts
and two people walking at random), the same warehouse frozen (every obstacle where the map
places it, none moving), and the built-in ``office`` (``maps/office.toml``: an occupancy-grid
office with a walker in the corridor and one in a room). Seeds are the report seeds 100 .. 100+K-1: no default was tuned on
them. Writes to ``DIR`` (default ``results/dynamic/``):

- ``fig_dynamic.png``: collisions and reward per epoch on each world, like Figures 7 and 8;
- ``trained.gif``: the first seed's trained RLNN driving greedily among the warehouse's movers;
- ``summary.md``: the last 100 epochs' collisions and reward per learner and world (IQM over
  seeds with 95% bootstrap intervals), and the probability that RLNN beats the table;
- ``<world>/``: each world's comparison folder (``compare.csv`` and one folder per run).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import rlnn
from rlnn import stats
from rlnn.experiments import _args, plotting

#: The first report seed (docs/RESULTS.md: defaults were chosen on seeds 0-31).
FIRST_SEED = 100
#: Epochs at the end over which a run's outcome is averaged.
TAIL = 100


@dataclass
class Args(_args.Common):
    """Settings; every field is also a command-line flag."""

    seeds: int = 8
    """Seeds per learner and world (report seeds from 100)."""
    epochs: int = 500
    """Epochs per run (paper 4.2: 500)."""
    steps_per_epoch: int = 1000
    """Steps per epoch (paper 4.2: 1000)."""
    office: str = "office"
    """The office map: the built-in one, or a map file."""
    gif_steps: int = 600
    """Greedy steps in trained.gif (0: no GIF)."""
    smooth: int = 10
    """Epochs of the curves' moving average."""
    out: str = "results/dynamic"
    """Output folder."""


def parse_args(argv: list[str] | None = None) -> Args:
    """Args from the command line: one ``--flag`` per field."""
    return _args.parse(Args, argv, "python -m rlnn.experiments.dynamic", __doc__.split("\n\n")[0], ("seeds", "epochs", "steps_per_epoch"))[0]


def frozen(map: rlnn.Map, out: Path) -> Path:
    """``map`` with every obstacle standing where the map places it, written as TOML."""
    data = map.to_dict()
    data["name"] = f"{map.name}-frozen"
    data["obstacles"] = [{k: v for k, v in o.items() if k != "motion"} for o in data["obstacles"]]
    path = out / f"{data['name']}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(rlnn.Map.from_dict(data).to_toml())
    return path


def worlds(args: Args, out: Path) -> dict[str, str]:
    """World name to the map the runs take (built-in name or file)."""
    return {
        "warehouse": "warehouse",
        "warehouse-frozen": str(frozen(rlnn.Map.builtin("warehouse"), out)),
        "office": args.office,
    }


def train_all(args: Args, out: Path) -> dict[str, list[rlnn.Run]]:
    """Every world's comparison: both learners, every seed; finished runs are kept."""
    seeds = range(FIRST_SEED, FIRST_SEED + args.seeds)
    return {
        name: rlnn.compare(
            map=map_,
            out=out / name,
            seeds=seeds,
            epochs=args.epochs,
            steps_per_epoch=args.steps_per_epoch,
            workers=args.workers or None,
            progress=not args.quiet,
        )
        for name, map_ in worlds(args, out).items()
    }


def curves(runs: list[rlnn.Run], algo: str, column: str) -> npt.NDArray[np.float64]:
    """(seeds, epochs) of ``column`` for the runs of ``algo``."""
    return np.stack([np.asarray(r.metrics[column], dtype=np.float64) for r in runs if r.config["algo"] == algo])


def figure(results: dict[str, list[rlnn.Run]], args: Args, out: Path) -> Path:
    """Collisions (top) and reward (bottom) per epoch, a column per world."""
    fig = plotting.new_figure(4.2 * len(results), 6.4)
    axes = fig.subplots(2, len(results), squeeze=False)
    for col, (world, runs) in enumerate(results.items()):
        for row, (column, ylabel) in enumerate((("collisions", "collisions per epoch"), ("reward", "reward per epoch"))):
            ax = axes[row][col]
            for algo in ("rlnn", "tabular"):
                values = np.stack([plotting.moving_average(v, args.smooth) for v in curves(runs, algo, column)])
                epochs = np.arange(1, values.shape[1] + 1)
                colour = plotting.COLOURS.get(algo)
                if len(values) > 1:
                    mean, low, high = stats.band(values)
                    ax.fill_between(epochs, low, high, color=colour, alpha=0.2, linewidth=0)
                else:
                    mean = values[0]
                ax.plot(epochs, mean, color=colour, linewidth=1.3, label=plotting.LABELS.get(algo, algo))
            ax.set_title(world if row == 0 else "", fontsize=10)
            ax.set_xlabel(f"epoch ({args.steps_per_epoch} steps)" if row == 1 else "")
            ax.set_ylabel(ylabel if col == 0 else "")
            ax.grid(alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(fontsize=7)
    fig.suptitle(
        f"Learning among moving obstacles: mean of {args.seeds} seeds, {args.smooth}-epoch moving average, "
        "band: 95% bootstrap interval of the mean",
        fontsize=9,
    )
    return plotting.save(fig, out / "fig_dynamic.png")


def animation(run: rlnn.Run, map_: str, args: Args, out: Path) -> Path | None:
    """The trained robot acting greedily among the movers, sensor rays drawn."""
    if args.gif_steps <= 0:
        return None
    return plotting.greedy_gif(run, map_, out / "trained.gif", steps=args.gif_steps, width=480)


def summary(results: dict[str, list[rlnn.Run]], args: Args, wall: float) -> str:
    """The tail means per learner and world, with intervals, and P(RLNN beats the table)."""
    tail = min(TAIL, args.epochs)
    lines = [
        "# Learning among moving obstacles",
        "",
        f"`python -m rlnn.experiments.dynamic --seeds {args.seeds} --epochs {args.epochs}` "
        f"(seeds {FIRST_SEED}-{FIRST_SEED + args.seeds - 1}; {wall:.0f} s of wall time).",
        "",
        f"Per run: the mean over its last {tail} epochs. Across runs: IQM [95% bootstrap interval].",
        "P(RLNN better): the probability that an RLNN run beats a tabular run (fewer collisions; more reward).",
        "",
        "| world | learner | collisions / epoch | reward / epoch |",
        "|---|---|---|---|",
    ]
    better: list[str] = []
    for world, runs in results.items():
        outcome: dict[str, dict[str, Any]] = {}
        for algo in ("rlnn", "tabular"):
            outcome[algo] = {c: curves(runs, algo, c)[:, -tail:].mean(axis=1) for c in ("collisions", "reward")}
            row = " | ".join(str(stats.interval(outcome[algo][c])) for c in ("collisions", "reward"))
            lines.append(f"| {world} | {plotting.LABELS.get(algo, algo)} | {row} |")
        p_coll = stats.probability_of_improvement(outcome["rlnn"]["collisions"], outcome["tabular"]["collisions"], lower_is_better=True)
        p_rew = stats.probability_of_improvement(outcome["rlnn"]["reward"], outcome["tabular"]["reward"])
        better.append(f"| {world} | {p_coll} | {p_rew} |")
    lines += ["", "| world | P(RLNN better): collisions | P(RLNN better): reward |", "|---|---|---|", *better, ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    out, results, wall = _args.trained(train_all, args)
    written = [figure(results, args, out)]
    first = next(r for r in results["warehouse"] if r.config["algo"] == "rlnn" and r.config["seed"] == FIRST_SEED)
    gif = animation(first, "warehouse", args, out)
    if gif is not None:
        written.append(gif)
    return _args.finish(out, written, summary(results, args, wall), args.quiet)


if __name__ == "__main__":
    sys.exit(main())
