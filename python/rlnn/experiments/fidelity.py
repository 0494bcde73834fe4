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
import csv
import json
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import rlnn
from rlnn import stats
from rlnn.experiments.measures import RunOutcome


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


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    """A run's ``metrics.csv`` as one float array per column."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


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
        trials.append(Trial(run, int(info["seed"]), info["algo"], label, read_metrics(run / "metrics.csv")))
    return trials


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
        "| reward, last 50: mean [95% CI] | IQM [95% CI] | learned by (median) | coverage |"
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
        ]
        if tabular:
            cells += [f"{r['states_visited']:,.0f}", f"{r['table_bytes'] / 2**20:,.1f} MiB"] if "states_visited" in r else ["-", "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rlnn.experiments.fidelity", description=__doc__.split("\n\n")[0])
    parser.add_argument("specs", nargs="+", type=Path, help="sweep specs (TOML)")
    parser.add_argument("--out", type=Path, default=Path("results/fidelity"), help="output folder")
    parser.add_argument("--no-run", action="store_true", help="only summarise what the folders hold")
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
