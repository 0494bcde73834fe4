"""The report of bench/run.py: figures, rates as text, and the `bench:peers` section of
docs/BENCHMARKS.md, rewritten in place between its markers."""

from __future__ import annotations

import datetime as dt
import os
import platform
import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

import rlnn
from measure import cpu_model, version_of

BEGIN, END = "<!-- bench:peers:start -->", "<!-- bench:peers:end -->"


def plot(path: Path, xs, series: dict[str, list[float]], xlabel: str, ylabel: str, title: str, logx=True, logy=True):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for label, ys in series.items():
        pts = [(x, y) for x, y in zip(xs, ys) if y is not None]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=label)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if len(series) > 1:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt_rate(r: float | None) -> str:
    if r is None:
        return "not run"
    if r >= 1e6:
        return f"{r / 1e6:.2f} M"
    if r >= 1e3:
        return f"{r / 1e3:.1f} k"
    return f"{r:.0f}"


@dataclass
class Results:
    """Everything one run of the suite measured, as report.py writes it up."""

    quick: bool
    #: How the CLI was obtained ("built now", ...).
    build: str
    #: Wall seconds of the whole suite.
    total: float = 0.0
    #: (system, env steps/s or None, how) rows of the peers table.
    rows: list[tuple[str, float | None, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    r_np: float = 0.0
    r_cli: float = 0.0
    r_ir: float | None = None
    #: The 180-beam LiDAR scene: `rlnn bench env --config bench/lidar_paper.toml` and IR-SIM.
    r_lidar: float = 0.0
    r_ir_lidar: float | None = None
    #: VecEnv peak RSS per world (KiB), measured with per_world_n worlds.
    per_world: float = 0.0
    per_world_n: int = 0
    #: (thousands of steps, rlnn, SB3 epsilon, SB3 Boltzmann) collisions per 1000 steps.
    curves: tuple[list[int], list[int], list[int], list[int]] | None = None
    crit: list[tuple[str, str]] = field(default_factory=list)
    counts: list[int] = field(default_factory=list)
    g_rust: list[float] = field(default_factory=list)
    g_np: list[float] = field(default_factory=list)
    ep: int = 0
    sp: int = 0
    hidden: list[int] = field(default_factory=list)
    g_hidden: list[float] = field(default_factory=list)
    batches: list[int] = field(default_factory=list)
    g_batch: list[float] = field(default_factory=list)
    sp_e: int = 0
    epochs: list[int] = field(default_factory=list)
    g_epochs: list[float] = field(default_factory=list)
    load_start: float = 0.0
    repeats: int = 1
    #: Worst and best rate of each VecEnv size over the repeats.
    spread: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: Env steps/s of `rlnn.Env.step` and of `rlnn.VecEnv` with 64 worlds.
    r_env_py: float = 0.0
    r_vec64: float = 0.0
    #: Wall seconds of the paper run (`rlnn train`, RLNN) and its env steps.
    t_rlnn: float = 0.0
    steps_total: int = 0
    #: SB3 DQN's env steps/s (epsilon-greedy), when installed.
    r_sb3: float | None = None
    #: The one-ray-per-sensor comparison (bench/lean_numpy_env.py's LeanResult).
    lean: Any = None


def readme_figures(res: Results) -> list[str]:
    """Every speed README quotes, as this run measured it, each beside its peer: the lines
    README's Speed section is written from."""
    def times(a: float | None, b: float | None, peer: str) -> str:
        return f"{a / b:,.0f}x {peer}" if a and b else f"{peer}: not run"

    train_rate = res.steps_total / res.t_rlnn if res.t_rlnn else None
    crit = dict(res.crit)
    step = next((t for n, t in crit.items() if n.startswith("env_step")), "not run")
    lines = [
        "README figures, this run:",
        f"- one env step on `paper` under criterion: {step}",
        f"- `rlnn bench env` (CLI, one core): {fmt_rate(res.r_cli)} steps/s, {times(res.r_cli, res.r_np, 'the NumPy env')}, "
        f"{times(res.r_cli, res.r_ir, 'IR-SIM')}",
        f"- `rlnn.Env.step` from Python: {fmt_rate(res.r_env_py)} steps/s, {times(res.r_env_py, res.r_np, 'the NumPy env')}; "
        f"`rlnn.VecEnv`, 64 worlds: {fmt_rate(res.r_vec64)} steps/s, {times(res.r_vec64, res.r_np, 'the NumPy env')}",
        f"- the paper run, `rlnn train` (RLNN, {res.steps_total:,} steps): {res.t_rlnn:.2f} s, "
        f"{times(train_rate, res.r_sb3, 'the env steps/s of SB3 DQN')}",
    ]
    lines.append(
        f"- a 180-beam 5 m LiDAR on `paper`, `rlnn bench env --config bench/lidar_paper.toml`: "
        f"{fmt_rate(res.r_lidar)} steps/s, {times(res.r_lidar, res.r_ir_lidar, 'IR-SIM on the same LiDAR')}"
    )
    if res.lean is not None:
        lines.append(f"- one ray per sensor, `rlnn bench env --config`: {times(res.lean.ours, res.lean.lean, 'the lean NumPy env')}")
    return lines


def table(res: Results) -> list[str]:
    """The peers table: each system's rate and its ratio to the NumPy env."""
    lines = ["| system | env steps/s | x NumPy env | how |", "|---|---|---|---|"]
    for name, r, how in res.rows:
        ratio = "" if r is None else f"{r / res.r_np:,.1f}x"
        lines.append(f"| {name} | {fmt_rate(r)} | {ratio} | {how} |")
    return lines


def _row(xs: list[Any], ys: list[float], unit: str, digits: int = 0) -> str:
    return " | ".join(f"{x:,}: {y:,.{digits}f} {unit}" for x, y in zip(xs, ys))


def section(res: Results) -> str:
    """The `bench:peers` section, markers included."""
    q = res.quick
    ir_ratio = f"{res.r_cli / res.r_ir:,.0f}x" if res.r_ir else "n/a"
    today = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    cores = os.cpu_count()
    vers = (
        f"rlnn {rlnn.__version__}, Python {platform.python_version()}, NumPy {np.__version__}, "
        f"gymnasium {gymnasium.__version__}, IR-SIM {version_of('ir-sim') or 'not installed'}, "
        f"{subprocess.run(['rustc', '--version'], capture_output=True, text=True).stdout.strip() if shutil.which('rustc') else 'rustc ?'}"
    )
    curves, crit = res.curves, res.crit
    sec = [
        BEGIN,
        "## Peers, measured side by side" + (" (QUICK RUN: tiny sizes, numbers meaningless)" if q else ""),
        "",
        f"`.venv/bin/python bench/run.py{' --quick' if q else ''}` on {cores} cores of an `{cpu_model()}`, {today}; {vers}. "
        f"CLI: {res.build}. Suite wall time {res.total:.0f} s.",
        "",
        "Uniformly random actions on the `paper` map, the same scene in every system; each ratio is "
        "to the NumPy env measured in the same run. The NumPy env (bench/numpy_env.py) reproduces "
        "rlnn's scene and rules (its readings match `rlnn.Env` to 3e-5 and its collisions exactly "
        "along a 3,000-step random walk); IR-SIM runs the same obstacles with a diff-drive disc robot "
        "and an 8-beam lidar of the same reach (its lidar is a 360-degree fan, not rlnn's bearings).",
        "",
        *table(res),
        "",
        *readme_figures(res),
        "",
        f"Rust core over IR-SIM: {ir_ratio}. `VecEnv` memory: {res.per_world:.1f} KiB of peak RSS per world "
        f"(a child holding {res.per_world_n} worlds against one holding 1).",
        "",
        "Each stepping figure is the best of " + str(res.repeats) + " timed repeats; `VecEnv` worst..best: "
        + "; ".join(f"{k.split()[1]} worlds {fmt_rate(lo)}..{fmt_rate(hi)}" for k, (lo, hi) in res.spread.items())
        + f". Load average (1 min) at the start of the run: {res.load_start:.1f}, at the end: {os.getloadavg()[0]:.1f}.",
        "",
        *[f"- {n}" for n in res.notes],
        "",
        *(
            [
                f"Learning at equal env steps (collisions per 1000 steps, seed 0, {len(curves[0])} x 1000 steps; "
                f"sums {sum(curves[1])}, {sum(curves[2])}, {sum(curves[3])}; last 10: {sum(curves[1][-10:])}, {sum(curves[2][-10:])}, {sum(curves[3][-10:])}): "
                f"rlnn {curves[1]}; SB3 DQN epsilon-greedy {curves[2]}; SB3 DQN Boltzmann {curves[3]}. "
                "![learning curves](figures/bench_learning_curves.png)",
                "",
            ]
            if curves
            else []
        ),
        *(
            [
                "Criterion (`cargo bench -p rlnn-core --bench env_step|train_step -- --warm-up-time 1 --measurement-time 2`, median):",
                "",
                "| bench | time |",
                "|---|---|",
                *[f"| `{n}` | {t} |" for n, t in crit],
                "",
            ]
            if crit
            else []
        ),
        "### Growth",
        "",
        f"Step cost against obstacle count (lattice maps, discs and boxes every 1.4 m; Rust via "
        f"`rlnn bench env --map`, ns/step): {_row(res.counts, res.g_rust, 'ns')}. NumPy env: {_row(res.counts, res.g_np, 'ns')}. "
        "![step vs obstacles](figures/bench_step_vs_obstacles.png)",
        "",
        f"Training cost, `rlnn.train` with {res.ep} epochs x {res.sp} steps, us per env step including its update: "
        f"hidden size {_row(res.hidden, res.g_hidden, 'us', 2)}; batch size {_row(res.batches, res.g_batch, 'us', 2)}. "
        "![train vs hidden](figures/bench_train_vs_hidden.png) ![train vs batch](figures/bench_train_vs_batch.png)",
        "",
        f"Total time against epochs (`rlnn train --epochs E --steps-per-epoch {res.sp_e} --checkpoint-every 0`): "
        f"{_row(res.epochs, res.g_epochs, 's', 2)}. ![time vs epochs](figures/bench_time_vs_epochs.png)",
        END,
    ]
    return "\n".join(sec)


def write_section(out_md: Path, block: str, begin: str, end: str) -> None:
    """Put ``block`` in place of the text from ``begin`` to ``end`` in ``out_md`` (markers
    included: ``block`` brings its own), or at the file's end if it has none (a new file if
    there is none): how bench/learning.py and bench/nav_learning.py keep their sections."""
    text = out_md.read_text() if out_md.exists() else ""
    if begin in text and end in text:
        text = re.sub(re.escape(begin) + ".*?" + re.escape(end), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip("\n") + ("\n\n" if text else "") + block + "\n"
    out_md.write_text(text)


def write(out_md: Path, block: str) -> None:
    """Put ``block`` between the markers of ``out_md`` (in place of its "Not measured yet"
    section, or at its end, if it has no markers; a new file if there is none)."""
    text = out_md.read_text() if out_md.exists() else "# Benchmarks\n"
    if BEGIN in text and END in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    elif "## Not measured yet" in text:
        text = re.sub(r"## Not measured yet.*?(?=\n## |\Z)", lambda _: block + "\n", text, flags=re.S)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    out_md.write_text(text)
