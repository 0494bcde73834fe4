"""The fidelity studies behind docs/RESULTS.md: every sweep spec under ``sweeps/`` expands to
the trials its axes make, and ``python -m rlnn.experiments.fidelity`` runs a study's spec (cut
to one epoch) and writes its summary table, a row per setting."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

import pytest

import rlnn
from rlnn.experiments import fidelity

REPO = Path(__file__).resolve().parents[1]
SPECS = sorted((REPO / "sweeps").rglob("*.toml"))


def grid_points(params: dict[str, Any]) -> int:
    """Points of a spec's grid: the product of its list axes (a distribution, a table with one
    of the draw keys, adds none; any other table holds more keys)."""
    points = 1
    for value in params.values():
        if isinstance(value, list):
            points *= len(value)
        elif isinstance(value, dict) and not {"uniform", "log_uniform", "choice"} & value.keys():
            points *= grid_points(value)
    return points


def test_the_specs_are_found() -> None:
    assert len([s for s in SPECS if s.parent.name == "fidelity"]) >= 9
    assert REPO / "sweeps" / "paper_lr.toml" in SPECS


@pytest.mark.parametrize("spec", SPECS, ids=lambda p: str(p.relative_to(REPO / "sweeps")))
def test_every_sweep_spec_expands_to_the_trials_its_axes_make(spec: Path) -> None:
    raw = tomllib.loads(spec.read_text())
    seeds = raw.get("seeds", 1)
    seeds = list(range(seeds)) if isinstance(seeds, int) else seeds
    expected = raw.get("samples", 1) * grid_points(raw.get("params", {})) * len(raw.get("maps", [0])) * len(raw.get("algos", [0])) * len(seeds)
    trials = rlnn.expand_sweep(spec)
    assert len(trials) == expected
    assert len({t["name"] for t in trials}) == len(trials)
    assert {t["seed"] for t in trials} == set(seeds)
    for key, value in raw.get("base", {}).items():
        if not isinstance(value, dict):
            assert all(t["config"][key] == value for t in trials), key
    for t in trials:
        # Each trial's config is one the trainer accepts.
        assert rlnn.resolve_config(t["config"])["seed"] == t["seed"]


def one_epoch(spec: Path, folder: Path, seeds: int = 2, steps: int = 50) -> Path:
    """``spec`` cut to ``seeds`` seeds and one epoch of ``steps`` steps, under its own name in
    ``folder``."""
    text = re.sub(r"(?m)^seeds = .*$", f"seeds = {seeds}", spec.read_text())
    assert "[base]\n" in text, spec
    text = text.replace("[base]\n", f"[base]\nepochs = 1\nsteps_per_epoch = {steps}\n", 1)
    out = folder / spec.name
    out.write_text(text)
    return out


def table_rows(markdown: str) -> list[list[str]]:
    """The body rows of a summary's table, as cells."""
    lines = [line for line in markdown.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines[1:]]


#: Two studies of docs/RESULTS.md's claims table and the settings their summaries name, in the
#: specs' order.
STUDIES = {
    "report": [
        "defaults",
        "rlnn.collision_memory = 0, rlnn.collision_share = 0.0, rlnn.gamma = 0.9, rlnn.optimizer.learning_rate = 0.05, "
        "rlnn.optimizer.lr_half_life = 0, rlnn.optimizer.max_grad_norm = 0.0, rlnn.replay_capacity = 10000, rlnn.target_sync_every = 0",
    ],
    "reward": [
        "env.reward.left_forward = 0.0, env.reward.right_forward = 0.0",
        "env.reward.left_forward = -0.01, env.reward.right_forward = -0.01",
    ],
}


@pytest.mark.parametrize("study", sorted(STUDIES))
def test_the_fidelity_summary_of_a_one_epoch_study_has_a_row_per_setting(
    study: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = one_epoch(REPO / "sweeps" / "fidelity" / f"{study}.toml", tmp_path)
    out = tmp_path / "results"
    assert fidelity.main([str(spec), "--out", str(out)]) == 0
    written = (out / f"{study}.md").read_text()
    assert written in capsys.readouterr().out
    assert written.startswith(f"## {study}\n")
    rows = table_rows(written)
    assert [r[0] for r in rows] == STUDIES[study], written
    assert all(r[1] == "2" and r[2].endswith("/2") for r in rows), written
    # The clean runs it counts are the trials without a collision in their epoch.
    trials = rlnn.expand_sweep(spec)
    clean = sum(int(rlnn.Run.load(out / study / t["name"]).metrics["collisions"][-1]) == 0 for t in trials)
    assert sum(int(r[2].split("/")[0]) for r in rows) == clean


def test_the_fidelity_summary_of_a_tabular_resolution_study_counts_states_and_draws_its_figure(tmp_path: Path) -> None:
    spec = tmp_path / "resolution.toml"
    spec.write_text(
        'seeds = 2\nalgos = ["tabular"]\n\n[base]\nepochs = 1\nsteps_per_epoch = 50\ncheckpoint_every = 0\n\n'
        "[params]\ntabular = [{ bins = 2 }, { bins = 3 }, { bins = 3, bin_edges = [0.2, 0.5] }]\n"
    )
    out = tmp_path / "results"
    assert fidelity.main([str(spec), "--out", str(out)]) == 0
    rows = table_rows((out / "resolution.md").read_text())
    assert len(rows) == 3 and all(r[0].startswith("tabular: ") for r in rows)
    # States visited, then the table's size: bins^8 states of 5 float32 values.
    for r, bins in zip(rows, (2, 3, 3)):
        assert r[-1] == f"{bins**8 * 5 * 4 / 2**20:,.1f} MiB", r
        visited = float(r[-2].replace(",", ""))
        assert 1 <= visited <= 2 * 50, r
    assert (out / "fig_baseline_resolution.png").stat().st_size > 0
