"""The studies behind docs/RESULTS.md's claims table: many seeds of several settings, run as
sweeps, summarised with interval statistics.

    python -m rlnn.experiments.fidelity SPEC [SPEC ...] --out DIR [--label NAME=SPEC ...]

Each SPEC is a sweep spec (``sweeps/fidelity/*.toml``); its trials run with ``rlnn.sweep`` into
``DIR/<spec name>/`` (a sweep already there is resumed, finished trials are not run again), and
``DIR/<spec name>.md`` gets a table with a row per setting: the seeds, how many ended clean, how
many collapsed, the mean and IQM of the last-50-epoch collisions and reward with 95% bootstrap
intervals, the median learned-by epoch, coverage, and for tabular learners the states visited
and the table's size. The measures are defined in :mod:`rlnn.experiments.measures`.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import rlnn
from rlnn import stats
from rlnn.experiments.measures import RunOutcome, hull_area


@dataclass
class Trial:
    """One finished trial of a sweep: its swept values and its per-epoch metrics."""

    folder: Path
    seed: int
    algo: str
    setting: str
    metrics: dict[str, np.ndarray]
    outcome: RunOutcome = field(init=False)

    def __post_init__(self) -> None:
        self.outcome = RunOutcome.of(self.metrics["collisions"], self.metrics["reward"], self.metrics["forward_share"])


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else k, v, out)
    else:
        out[prefix] = value


def load_trials(folder: Path) -> list[Trial]:
    """The finished trials of a sweep folder, each labelled by the swept values that differ
    between its settings (``"defaults"`` where none does)."""
    raw = []
    for trial_json in sorted(folder.glob("*/trial.json")):
        run = trial_json.parent
        if not (run / "summary.json").exists():
            continue
        info = json.loads(trial_json.read_text())
        flat: dict[str, Any] = {}
        _flatten("", info.get("params", {}), flat)
        raw.append((run, info, flat))
    keys = sorted({k for _, _, f in raw for k in f})
    varying = [k for k in keys if len({json.dumps(f.get(k)) for _, _, f in raw}) > 1]
    defaults: dict[str, Any] = {}
    _flatten("", rlnn.resolve_config(None), defaults)
    trials = []
    for run, info, flat in raw:
        changed = [f"{k} = {json.dumps(flat[k])}" for k in varying if k in flat and flat[k] != defaults.get(k)]
        label = ", ".join(changed) or "defaults"
        if info["algo"] != "rlnn" or len({i["algo"] for _, i, _ in raw}) > 1:
            label = f"{info['algo']}: {label}"
        trials.append(Trial(run, int(info["seed"]), info["algo"], label, dict(rlnn.Run.load(run).metrics)))
    return trials


def last_epoch_path(run: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """x, y and collision flags of the run's last epoch, kept whole in its trajectories."""
    full = [t for t in rlnn.Run.load(run).trajectories if t.kind == "full"]
    if not full:
        return None
    last = max(full, key=lambda t: t.epoch)
    return np.asarray(last.x, dtype=np.float64), np.asarray(last.y, dtype=np.float64), np.asarray(last.collision, dtype=bool)


def last_epoch_hull(run: Path) -> float:
    """Area of the convex hull of the last epoch's path: small for a robot that circles."""
    path = last_epoch_path(run)
    return 0.0 if path is None else hull_area(path[0], path[1])


def median_coverage_trial(group: list[Trial]) -> Trial:
    """The trial of median last-50-epoch coverage (the lower middle one; ties to the lower seed):
    the run a figure shows, by a rule fixed in advance."""
    key = [(float(t.metrics["coverage"][-50:].mean()), t.seed) for t in group]
    order = sorted(range(len(group)), key=lambda i: key[i])
    return group[order[(len(group) - 1) // 2]]


def trajectory_figure(trial: Trial, title: str, path: Path) -> Path:
    """Figure 7b of one run: its last epoch whole, on the map."""
    from rlnn.experiments import plotting

    config = json.loads(json.dumps(rlnn.resolve_config(str(trial.folder / "config.toml"))))
    radius = config["env"]["robot"]["diameter"] / 2
    fig = plotting.new_figure(6.0, 6.4)
    ax = fig.add_subplot()
    plotting.draw_map(ax, rlnn.load_map(config["map"]), robot_radius=radius, sensor_range=config["env"]["sensors"]["range"])
    x, y, hit = last_epoch_path(trial.folder) or (np.zeros(1), np.zeros(1), np.zeros(1, dtype=bool))
    plotting.draw_trajectory(ax, x, y, hit, colour=plotting.COLOURS["rlnn"], robot_radius=radius, footprints=5)
    ax.set_title(f"{title}\nseed {trial.seed} (median coverage): {int(hit.sum())} collisions, hull {hull_area(x, y):.1f} m²", fontsize=9)
    return plotting.save(fig, path)


def table_size(run: Path) -> tuple[int, int] | None:
    """For a tabular run: (states visited, bytes of the table), read from its model file. A
    state counts as visited once an update has moved one of its values off zero."""
    try:
        q = rlnn.QTable.load(run / "model.safetensors").q_table
    except rlnn.RlnnError:
        return None
    return int(np.count_nonzero(np.any(q != 0.0, axis=1))), int(q.nbytes)


def summarise(trials: list[Trial]) -> list[dict[str, Any]]:
    """A row per setting, in the order settings first appear."""
    by_setting: dict[str, list[Trial]] = defaultdict(list)
    for t in trials:
        by_setting[t.setting].append(t)
    rows = []
    for setting, group in by_setting.items():
        out = [t.outcome for t in group]
        last = np.array([o.last50_collisions for o in out])
        reward = np.array([o.last50_reward for o in out])
        learned = [o.learned_by for o in out]
        row: dict[str, Any] = {
            "setting": setting,
            "seeds": len(group),
            "clean": sum(o.clean for o in out),
            "collapsed": sum(o.collapsed for o in out),
            "spinning": sum(o.spinning for o in out),
            "collisions_mean": stats.interval(last, "mean") if len(group) > 1 else None,
            "collisions_iqm": stats.interval(last, "iqm") if len(group) > 1 else None,
            "reward_mean": stats.interval(reward, "mean") if len(group) > 1 else None,
            "reward_iqm": stats.interval(reward, "iqm") if len(group) > 1 else None,
            "learned_median": float(np.median([e for e in learned if e is not None])) if any(e is not None for e in learned) else None,
            "never_learned": sum(e is None for e in learned),
            "coverage": float(np.mean([t.metrics["coverage"][-50:].mean() for t in group])),
            "hull": float(np.mean([last_epoch_hull(t.folder) for t in group])),
            "last50": last,
        }
        sizes = [table_size(t.folder) for t in group if t.algo == "tabular"]
        if sizes and all(s is not None for s in sizes):
            row["states_visited"] = float(np.mean([s[0] for s in sizes if s]))
            row["table_bytes"] = sizes[0][1] if sizes[0] else 0
        rows.append(row)
    return rows


def markdown(rows: list[dict[str, Any]], title: str) -> str:
    """The rows as a markdown table."""
    tabular = any("states_visited" in r for r in rows)
    head = (
        "| setting | seeds | clean | collapsed | spinning | collisions, last 50: mean [95% CI] | IQM [95% CI] "
        "| reward, last 50: mean [95% CI] | IQM [95% CI] | learned by (median) | coverage | hull of the last epoch |"
        + (" states visited | table |" if tabular else "")
    )
    lines = [f"## {title}", "", head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        learned = "-" if r["learned_median"] is None else f"{r['learned_median']:.0f}"
        if r["never_learned"]:
            learned += f" ({r['never_learned']} never)"
        cells = [
            r["setting"],
            str(r["seeds"]),
            f"{r['clean']}/{r['seeds']}",
            str(r["collapsed"]),
            str(r["spinning"]),
            str(r["collisions_mean"]),
            str(r["collisions_iqm"]),
            str(r["reward_mean"]),
            str(r["reward_iqm"]),
            learned,
            f"{100 * r['coverage']:.1f}%",
            f"{r['hull']:.1f} m²",
        ]
        if tabular:
            cells += [f"{r['states_visited']:,.0f}", f"{r['table_bytes'] / 2**20:,.1f} MiB"] if "states_visited" in r else ["-", "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def resolution_figure(rows: list[dict[str, Any]], rlnn_row: dict[str, Any] | None, path: Path) -> Path:
    """``fig_baseline_resolution.png``: the tabular learner's last-50-epoch collisions and reward
    (means with 95% intervals), learned-by epoch and states visited against its bins per reading,
    the RLNN's level beside it as a band."""
    from rlnn.experiments import plotting

    def bins_of(setting: str) -> tuple[int, bool]:
        flat = dict(part.split(" = ") for part in setting.split(": ", 1)[-1].split(", ") if " = " in part)
        bins = int(flat.get("tabular.bins", "3"))
        return bins, "tabular.bin_edges" in flat

    fig = plotting.new_figure(9.0, 6.4)
    axes = fig.subplots(2, 2).ravel()
    panels = [
        ("collisions_mean", "collisions per epoch, last 50"),
        ("reward_mean", "reward per epoch, last 50"),
        ("learned_median", "learned by epoch (median)"),
        ("states_visited", "states visited (mean)"),
    ]
    for ax, (key, title) in zip(axes, panels):
        for uneven, marker, colour, name in ((False, "o", plotting.COLOURS["tabular"], "evenly spaced bins"), (True, "s", "#9467bd", "bins finer near obstacles")):
            points = sorted((bins_of(r["setting"])[0], r) for r in rows if bins_of(r["setting"])[1] == uneven)
            if not points:
                continue
            x = np.array([b for b, _ in points], dtype=float)
            values = [r[key] for _, r in points]
            if isinstance(values[0], stats.Interval):
                y = np.array([v.estimate for v in values])
                err = np.array([[v.estimate - v.low for v in values], [v.high - v.estimate for v in values]])
                ax.errorbar(x, y, yerr=err, marker=marker, color=colour, capsize=3, linestyle="-" if not uneven else "none", label=f"normal RL, {name}")
            else:
                ax.plot(x, np.array(values, dtype=float), marker=marker, color=colour, linestyle="-" if not uneven else "none", label=f"normal RL, {name}")
        if rlnn_row is not None and isinstance(rlnn_row.get(key), stats.Interval):
            i = rlnn_row[key]
            ax.axhspan(i.low, i.high, color=plotting.COLOURS["rlnn"], alpha=0.2, linewidth=0)
            ax.axhline(i.estimate, color=plotting.COLOURS["rlnn"], label="RLNN (defaults), 95% CI")
        elif rlnn_row is not None and key == "learned_median" and rlnn_row.get(key) is not None:
            ax.axhline(rlnn_row[key], color=plotting.COLOURS["rlnn"], label="RLNN (defaults)")
        if key == "states_visited":
            ax.set_yscale("log")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("bins per reading (states = bins^8)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Tabular Q-learning against its state resolution, 16 seeds each (sweeps/fidelity/resolution.toml)", fontsize=10)
    return plotting.save(fig, path)


def main(argv: list[str] | None = None) -> int:
    # Its options are not an Args dataclass (the specs are positional): argparse shows each default.
    parser = argparse.ArgumentParser(
        prog="python -m rlnn.experiments.fidelity",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("specs", nargs="+", type=Path, help="sweep specs (TOML)")
    parser.add_argument("--out", type=Path, default=Path("results/fidelity"), help="output folder")
    parser.add_argument("--no-run", action="store_true", help="only summarise what the folders hold")
    parser.add_argument("--rlnn-beside", type=Path, default=None, help="a sweep folder of RLNN runs to draw beside the resolution study")
    parser.add_argument("--figures", action="store_true", help="Figure 7b of each setting's median-coverage seed")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for spec in args.specs:
        folder = args.out / spec.stem
        if not args.no_run:
            rlnn.sweep(str(spec), out=str(folder), plot=False, progress=False)
        rows = summarise(load_trials(folder))
        text = markdown(rows, spec.stem)
        (args.out / f"{spec.stem}.md").write_text(text)
        print(text)
        if args.figures:
            trials = load_trials(folder)
            for i, setting in enumerate(dict.fromkeys(t.setting for t in trials)):
                group = [t for t in trials if t.setting == setting]
                print(trajectory_figure(median_coverage_trial(group), f"{spec.stem}: {setting}", args.out / f"fig7b_{spec.stem}_{i}.png"))
        if spec.stem == "resolution":
            beside = None
            if args.rlnn_beside is not None:
                rlnn_rows = [r for r in summarise(load_trials(args.rlnn_beside)) if not r["setting"].startswith("tabular")]
                beside = rlnn_rows[0] if rlnn_rows else None
            print(resolution_figure(rows, beside, args.out / "fig_baseline_resolution.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
