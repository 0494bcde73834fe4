"""Learning at equal env steps, over several seeds: `rlnn train` (RLNN, defaults) against
Stable-Baselines3 DQN with the paper's network, epsilon-greedy and with rlnn's Boltzmann rule.

    .venv/bin/python bench/learning.py                         # 150,000 steps, 3 seeds (~15 min)
    .venv/bin/python bench/learning.py --quick --out /tmp/L.md  # tiny (CI smoke; numbers meaningless)

bench/run.py times the learners; this compares what they learn, which one seed cannot settle.
Each learner runs ``--seeds`` seeds for ``--steps`` env steps; collisions are counted per
1000 steps. SB3 runs go ``--jobs`` at a time in separate processes (nothing here is timed).
It rewrites the section between the ``bench:learning`` markers of ``--out`` and draws
``figures/bench_learning_seeds.png`` beside it. Needs torch and stable-baselines3 (the
``sb3`` extra); without them it says so and exits 0.
"""

from __future__ import annotations

import argparse
import datetime as dt
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

import rlnn  # noqa: E402
from report import write_section  # noqa: E402

BEGIN, END = "<!-- bench:learning:start -->", "<!-- bench:learning:end -->"
LEARNERS = ("RLNN (`rlnn train`, defaults)", "SB3 DQN, epsilon-greedy", "SB3 DQN, rlnn's Boltzmann rule")


def sb3_curve(steps: int, exploration: str, seed: int) -> list[int]:
    """Collisions per 1000 steps of one SB3 DQN run (in a worker process)."""
    from run import bench_sb3

    notes: list[str] = []
    result = bench_sb3(steps, notes, exploration=exploration, seed=seed)
    if result is None:
        raise RuntimeError("; ".join(notes))
    return result[1]


def rlnn_curve(steps: int, seed: int) -> list[int]:
    run = rlnn.train(seed=seed, epochs=steps // 1000, steps_per_epoch=1000, checkpoint_every=0, progress=False)
    return [int(c) for c in run.metrics["collisions"]]


def summary(curves: list[list[int]], tail: int) -> tuple[float, float, list[int]]:
    """Mean total collisions, mean collisions in the last ``tail`` thousand steps, per-seed totals."""
    totals = [sum(c) for c in curves]
    return sum(totals) / len(totals), sum(sum(c[-tail:]) for c in curves) / len(curves), totals


def plot(path: Path, curves: dict[str, list[list[int]]], block: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    for label, runs in curves.items():
        blocks = [[sum(c[i : i + block]) for i in range(0, len(c), block)] for c in runs]
        xs = [(i + 1) * block for i in range(len(blocks[0]))]
        mean = [sum(b[i] for b in blocks) / len(blocks) for i in range(len(xs))]
        lo = [min(b[i] for b in blocks) for i in range(len(xs))]
        hi = [max(b[i] for b in blocks) for i in range(len(xs))]
        (line,) = ax.plot(xs, mean, "o-", label=label.replace("`", ""))
        ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.15)
    ax.set_xlabel("env steps (x1000)")
    ax.set_ylabel(f"collisions per {block},000 steps")
    ax.set_title(f"Learning at equal env steps: mean of {len(next(iter(curves.values())))} seeds, band min..max", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=150_000, help="env steps per run (a multiple of 1000)")
    ap.add_argument("--seeds", type=int, default=3, help="seeds per learner (0, 1, ...)")
    ap.add_argument("--jobs", type=int, default=2, help="SB3 runs at a time")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "BENCHMARKS.md")
    ap.add_argument("--quick", action="store_true", help="2,000 steps, 2 seeds: checks the script runs")
    a = ap.parse_args(argv)
    if a.quick:
        a.steps, a.seeds = 2_000, 2
    if a.steps < 1000 or a.steps % 1000 or a.seeds < 1 or a.jobs < 1:
        ap.error("--steps must be a positive multiple of 1000, --seeds and --jobs at least 1")
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError:
        print("torch / stable-baselines3 not installed (pip install '.[sb3]'): nothing to compare.")
        return 0

    started = time.perf_counter()
    seeds = list(range(a.seeds))
    with ProcessPoolExecutor(max_workers=a.jobs, mp_context=get_context("spawn")) as pool:
        jobs = {(e, s): pool.submit(sb3_curve, a.steps, e, s) for e in ("epsilon", "boltzmann") for s in seeds}
        ours = [rlnn_curve(a.steps, s) for s in seeds]
        curves = {
            LEARNERS[0]: ours,
            LEARNERS[1]: [jobs[("epsilon", s)].result() for s in seeds],
            LEARNERS[2]: [jobs[("boltzmann", s)].result() for s in seeds],
        }
    wall = time.perf_counter() - started

    k = a.steps // 1000
    tail = max(1, k // 5)
    block = max(1, k // 10)
    stats = {label: summary(runs, tail) for label, runs in curves.items()}
    fig_dir = a.out.parent / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    plot(fig_dir / "bench_learning_seeds.png", curves, block)

    ours_total, ours_tail, _ = stats[LEARNERS[0]]
    best_total = min(stats[label][0] for label in LEARNERS[1:])
    best_tail = min(stats[label][1] for label in LEARNERS[1:])
    def relation(ours: float, theirs: float) -> str:
        return "at most" if ours <= theirs else "above"

    verdict = (
        f"In all, the RLNN's mean is {relation(ours_total, best_total)} the better SB3 learner's "
        f"({ours_total:.1f} against {best_total:.1f}); over the last {tail:,},000 steps it is "
        f"{relation(ours_tail, best_tail)} the better SB3 learner's ({ours_tail:.1f} against {best_tail:.1f})."
    )
    rows = [
        f"| {label} | {total:.1f} | {last:.1f} | {', '.join(str(t) for t in totals)} |"
        for label, (total, last, totals) in stats.items()
    ]
    block_text = "\n".join(
        [
            BEGIN,
            "## Learning at equal env steps, several seeds" + (" (QUICK RUN: numbers meaningless)" if a.quick else ""),
            "",
            f"`.venv/bin/python bench/learning.py{' --quick' if a.quick else f' --steps {a.steps} --seeds {a.seeds}'}`, "
            f"{dt.date.today().isoformat()}, {wall / 60:.1f} min: each learner on seeds {seeds[0]} to {seeds[-1]}, "
            f"{a.steps:,} env steps each, collisions counted per 1000 steps. SB3 DQN has the paper's network "
            "(`net_arch=[16]`, sigmoid), batch 32, `train_freq=1`, a 100,000-transition buffer, "
            "learning rate 0.02 and gamma 0.95, on rlnn's own gymnasium env.",
            "",
            f"| learner | collisions in all (mean) | in the last {tail:,},000 steps (mean) | per seed, in all |",
            "|---|---|---|---|",
            *rows,
            "",
            verdict,
            "",
            "![learning curves over seeds](figures/bench_learning_seeds.png)",
            END,
        ]
    )
    print(block_text)
    write_section(a.out, block_text, BEGIN, END)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
