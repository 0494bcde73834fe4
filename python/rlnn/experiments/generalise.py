"""Beyond the paper: do the learned policies generalise to rooms they never saw?

    python -m rlnn.experiments.generalise [--seeds K] [--epochs N] [--out DIR]

Trains both learners on the built-in ``paper`` map, and a domain-randomised variant of each that
trains on a freshly generated map every epoch (``random_map_each_epoch``), then evaluates every
trained policy greedily (paper eq. 2) for 1000 steps on the ``paper`` map and on 3 generated maps
never used in training. Writes to ``DIR`` (default ``results/generalise/``):

- ``generalise.csv``: one row per (variant, seed, evaluation map): collisions, reward, coverage;
- ``fig_generalise.png``: collisions and coverage per 1000 greedy steps on each map;
- ``summary.md``: the means, and what domain randomisation buys;
- ``maps/``: the evaluation maps as TOML; ``runs/``: each training run's folder.
"""

from __future__ import annotations

import csv
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import rlnn
from rlnn.experiments import _args, plotting

#: (name, learner, trained on a fresh random map each epoch)
VARIANTS = (("rlnn", "rlnn", False), ("rlnn-random", "rlnn", True), ("tabular", "tabular", False), ("tabular-random", "tabular", True))
#: Seeds of the evaluation maps: far from any seed a training run derives its maps from.
EVAL_MAP_SEEDS = (9001, 9002, 9003)


@dataclass
class Args(_args.Common):
    """Settings; every field is also a command-line flag."""

    seeds: int = 3
    """Training seeds per variant."""
    epochs: int = 300
    """Epochs per training run (1000 steps each)."""
    steps_per_epoch: int = 1000
    """Steps per training epoch."""
    eval_steps: int = 1000
    """Greedy steps per evaluation."""
    obstacles: int = 10
    """Obstacles per generated map (8 m x 8 m, sizes 0.2 to 0.4 m, gaps of at least 0.85 m, like `paper`)."""
    out: str = "results/generalise"
    """Output folder."""


def parse_args(argv: list[str] | None = None) -> Args:
    """Args from the command line: one ``--flag`` per field."""
    return _args.parse(Args, argv, "python -m rlnn.experiments.generalise", __doc__.split("\n\n")[0], ("seeds", "epochs", "steps_per_epoch", "eval_steps"))[0]


def generator(args: Args) -> dict[str, Any]:
    """The generated rooms: the paper map's size and passage width."""
    return {"width": 8.0, "height": 8.0, "obstacles": args.obstacles, "min_gap": 0.85, "min_size": 0.2, "max_size": 0.4}


def train_all(args: Args, out: Path) -> dict[tuple[str, int], rlnn.Run]:
    """Every (variant, seed) run, in parallel threads (the core releases the GIL)."""
    jobs = [(name, seed) for name, _, _ in VARIANTS for seed in range(args.seeds)]
    done = [0]

    def one(job: tuple[str, int]) -> rlnn.Run:
        name, seed = job
        _, algo, randomised = next(v for v in VARIANTS if v[0] == name)
        config = {"random_map_each_epoch": randomised, "generator": generator(args)}
        run = rlnn.train(
            config,
            map="paper",
            algo=algo,  # type: ignore[arg-type]
            seed=seed,
            epochs=args.epochs,
            steps_per_epoch=args.steps_per_epoch,
            checkpoint_every=0,
            out=out / "runs" / f"{name}-seed{seed}",
            overwrite=True,
            progress=False,
        )
        done[0] += 1
        if not args.quiet:
            print(f"[{done[0]}/{len(jobs)} runs] {name} seed {seed}: {run.summary['wall_seconds']:.1f} s", file=sys.stderr, flush=True)
        return run

    with ThreadPoolExecutor(max_workers=args.workers or os.cpu_count() or 1) as pool:
        return dict(zip(jobs, pool.map(one, jobs)))


def evaluation_maps(args: Args, out: Path) -> dict[str, rlnn.Map]:
    """``paper`` and the generated evaluation maps (also written to ``out/maps``)."""
    maps = {"paper": rlnn.load_map("paper")}
    (out / "maps").mkdir(parents=True, exist_ok=True)
    for seed in EVAL_MAP_SEEDS:
        m = rlnn.generate_map(seed, **generator(args))
        (out / "maps" / f"generated-{seed}.toml").write_text(m.to_toml())
        maps[f"generated-{seed}"] = m
    return maps


def evaluate_all(runs: dict[tuple[str, int], rlnn.Run], maps: dict[str, rlnn.Map], args: Args) -> list[dict[str, Any]]:
    """Every trained policy, greedily, on every evaluation map."""
    rows = []
    for (name, seed), run in sorted(runs.items()):
        if run.dir is None:
            raise ValueError(f"run {name} seed {seed} has no folder to evaluate")
        for map_name, m in maps.items():
            result = rlnn.evaluate(run.dir, map=m, steps=args.eval_steps, seed=0)
            rows.append({"variant": name, "seed": seed, "map": map_name, **{k: result[k] for k in ("collisions", "reward", "coverage")}})
    return rows


def figure(rows: list[dict[str, Any]], maps: list[str], out: Path) -> Path:
    """Collisions and coverage per map, one bar group per variant (mean over seeds, min-max)."""
    fig = plotting.new_figure(8.0, 3.6)
    names = [v[0] for v in VARIANTS]
    colours = {"rlnn": "#1f77b4", "rlnn-random": "#aec7e8", "tabular": "#d62728", "tabular-random": "#ff9896"}
    for k, (metric, label) in enumerate((("collisions", "collisions per 1000 greedy steps"), ("coverage", "share of the free map visited"))):
        ax = fig.add_subplot(1, 2, k + 1)
        width = 0.8 / len(names)
        for i, name in enumerate(names):
            values = [[r[metric] for r in rows if r["variant"] == name and r["map"] == m] for m in maps]
            mean = np.array([np.mean(v) for v in values])
            lo, hi = mean - np.array([np.min(v) for v in values]), np.array([np.max(v) for v in values]) - mean
            ax.bar(np.arange(len(maps)) + (i - (len(names) - 1) / 2) * width, mean, width, yerr=[lo, hi], color=colours[name], label=name, capsize=2)
        ax.set_xticks(np.arange(len(maps)), [m.replace("generated-", "gen ") for m in maps], fontsize=8)
        ax.set_xlabel("evaluation map (paper: seen in training)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, axis="y")
    fig.axes[0].legend(fontsize=7)
    fig.suptitle("Greedy policies on maps never seen in training (bars: mean over seeds; whiskers: min to max)", fontsize=9)
    return plotting.save(fig, out / "fig_generalise.png")


def _mean(rows: list[dict[str, Any]], key: str) -> float:
    return float(np.mean([r[key] for r in rows]))


def summary(rows: list[dict[str, Any]], args: Args, wall: float) -> str:
    """``summary.md``: means per variant on the seen map and on the unseen ones."""
    lines = [
        "# Generalisation to unseen maps: measured results",
        "",
        f"Command: `python -m rlnn.experiments.generalise --seeds {args.seeds} --epochs {args.epochs} "
        f"--eval-steps {args.eval_steps} --obstacles {args.obstacles}`; rlnn {rlnn.__version__}; training and "
        f"evaluation took {wall:.1f} s.",
        "",
        f"Means over {args.seeds} seeds of each variant, per {args.eval_steps} greedy steps.",
        "",
        "| variant | collisions on paper | reward on paper | collisions on unseen maps | reward on unseen maps | coverage on unseen maps |",
        "|---|---|---|---|---|---|",
    ]
    for name, _, _ in VARIANTS:
        seen = [r for r in rows if r["variant"] == name and r["map"] == "paper"]
        unseen = [r for r in rows if r["variant"] == name and r["map"] != "paper"]
        lines.append(
            f"| {name} | {_mean(seen, 'collisions'):.2f} | {_mean(seen, 'reward'):.2f} | {_mean(unseen, 'collisions'):.2f} "
            f"| {_mean(unseen, 'reward'):.2f} | {100 * _mean(unseen, 'coverage'):.1f}% |"
        )
    lines.append("")
    return "\n".join(lines)


def trained_and_evaluated(args: Args, out: Path) -> tuple[list[dict[str, Any]], dict[str, rlnn.Map]]:
    """Every run trained, then evaluated on the map it saw and on the held-out ones: the rows and the maps."""
    runs = train_all(args, out)
    maps = evaluation_maps(args, out)
    return evaluate_all(runs, maps, args), maps


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    out, (rows, maps), wall = _args.trained(trained_and_evaluated, args)
    with open(out / "generalise.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    written = [figure(rows, list(maps), out), out / "generalise.csv"]
    return _args.finish(out, written, summary(rows, args, wall), args.quiet)


if __name__ == "__main__":
    sys.exit(main())
