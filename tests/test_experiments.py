"""The paper reproduction end to end on a tiny budget: every file is written, and the data
behind each figure is what the runs measured."""

from __future__ import annotations

import csv
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import rlnn
from rlnn.experiments import paper, plotting

EPOCHS, STEPS, SEEDS, FIRST = 3, 100, 2, 100
SEED_LIST = list(range(FIRST, FIRST + SEEDS))
# A small normal-RL table keeps the test fast; the coarse table beside it.
NORMAL_BINS, COARSE_BINS = 4, 2
#: Each learner of the figures and the folder its runs are in.
FOLDERS = {"rlnn": ("runs", "rlnn"), "tabular": ("runs", "tabular"), "coarse": ("coarse", "tabular")}


def run_experiment(main: Callable[[list[str]], int], out: Path, files: tuple[str, ...], *argv: str) -> str:
    """``main`` run quietly into ``out`` with ``argv``: every one of ``files`` is written, and
    the summary's text is returned."""
    assert main([*argv, "--out", str(out), "--quiet"]) == 0
    for name in (*files, "summary.md"):
        assert (out / name).stat().st_size > 0, name
    return (out / "summary.md").read_text()


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("paper")
    argv = ["--seeds", str(SEEDS), "--epochs", str(EPOCHS), "--steps-per-epoch", str(STEPS), "--out", str(out), "--gif-steps", "20", "--quiet"]
    argv += ["--normal-bins", str(NORMAL_BINS), "--coarse-bins", str(COARSE_BINS)]
    assert paper.main(argv) == 0
    return out


def load(reproduction: Path, key: str, seed: int) -> rlnn.Run:
    folder, algo = FOLDERS[key]
    return rlnn.Run.load(reproduction / folder / f"{algo}-seed{seed}")


def test_every_file_is_written(reproduction: Path) -> None:
    for name in [
        "fig7a_early_trajectories.png",
        "fig7b_trained_trajectory.png",
        "fig8a_collisions.png",
        "fig8b_reward.png",
        "fig_coverage.png",
        "trained.gif",
        "summary.md",
        "compare.csv",
    ]:
        path = reproduction / name
        assert path.exists() and path.stat().st_size > 0, name
    assert (reproduction / "trained.gif").read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    for folder, algo in FOLDERS.values():
        for seed in SEED_LIST:
            assert (reproduction / folder / f"{algo}-seed{seed}" / "metrics.csv").exists()
    assert load(reproduction, "tabular", FIRST).config["tabular"]["bins"] == NORMAL_BINS
    assert load(reproduction, "coarse", FIRST).config["tabular"]["bins"] == COARSE_BINS


def test_figure_8_data_has_one_value_per_epoch_per_seed(reproduction: Path) -> None:
    with open(reproduction / "compare.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * SEEDS * EPOCHS  # RLNN and the normal RL
    runs = {key: [load(reproduction, key, s) for s in SEED_LIST] for key in FOLDERS}
    for column in ("collisions", "reward", "coverage"):
        data = paper.series(runs, column)
        for key in ("rlnn", "tabular"):
            assert data[key].shape == (SEEDS, EPOCHS)
            table = np.array([float(r[column]) for r in rows if r["algo"] == key]).reshape(SEEDS, EPOCHS)
            np.testing.assert_allclose(data[key], table, rtol=1e-6)


def test_figure_7_shows_the_seed_of_median_coverage() -> None:
    class Fake:
        def __init__(self, seed: int, coverage: float) -> None:
            self.config = {"seed": seed}
            self.metrics = {"coverage": np.full(60, coverage)}

    runs = [Fake(1, 0.3), Fake(2, 0.1), Fake(3, 0.2), Fake(4, 0.4)]
    # Coverage order 2, 3, 1, 4: the lower middle of four is seed 3.
    assert paper.median_coverage_run(runs).config["seed"] == 3  # type: ignore[arg-type]
    assert paper.median_coverage_run(runs[:3]).config["seed"] == 3  # type: ignore[arg-type]


def test_figure_7_collision_marks_match_the_metrics(reproduction: Path) -> None:
    run = load(reproduction, "rlnn", FIRST)
    longest = sorted((t for t in run.trajectories if t.kind == "longest"), key=lambda t: t.epoch)
    assert [t.epoch for t in longest] == list(range(1, EPOCHS + 1))
    for t in longest:
        # The longest stretch: one pose per collision-free step, plus where it began.
        assert int((~t.collision).sum()) == run.metrics["longest_free_steps"][t.epoch - 1] + 1
    (full,) = [t for t in run.trajectories if t.kind == "full"]
    assert full.epoch == EPOCHS
    assert int(full.collision.sum()) == run.metrics["collisions"][-1]


def test_summary_states_the_claims_the_numbers_and_their_intervals(reproduction: Path) -> None:
    text = (reproduction / "summary.md").read_text()
    assert "without undergoing any collision" in text and "better than" in text
    assert "P(fewer collisions)" in text and "95% percentile bootstrap" in text
    for key, label in (("rlnn", "| RLNN"), ("tabular", "| normal RL"), ("coarse", "| coarse table")):
        runs = [load(reproduction, key, s) for s in SEED_LIST]
        first = np.mean([r.summary["first_10"]["collisions"] for r in runs])
        (row,) = [line for line in text.splitlines() if line.startswith(label)]
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[2] == f"{first:.2f}", row
        last = np.mean([r.metrics["collisions"][-EPOCHS:].mean() for r in runs])
        # The mean of the last epochs' collisions, then its interval, which holds it.
        estimate, low, high = (float(v) for v in cells[6].replace("[", " ").replace("]", " ").replace(",", " ").split())
        assert estimate == pytest.approx(last, abs=5e-4) and low <= estimate <= high, row


def test_moving_average() -> None:
    np.testing.assert_allclose(plotting.moving_average([1, 2, 3, 4], 2), [1, 1.5, 2.5, 3.5])
    np.testing.assert_allclose(plotting.moving_average([1, 2, 3], 1), [1, 2, 3])


def test_bad_arguments_exit_with_a_usage_error() -> None:
    with pytest.raises(SystemExit) as e:
        paper.parse_args(["--seeds", "0"])
    assert e.value.code == 2


def test_generate_map_is_seeded_and_valid() -> None:
    a = rlnn.generate_map(5, obstacles=6)
    assert a == rlnn.generate_map(5, obstacles=6)
    assert a != rlnn.generate_map(6, obstacles=6)
    assert len(a.obstacles) == 6
    env = rlnn.Env(map=a, seed=0)
    assert env.robot_fits(*env.start)
    with pytest.raises(rlnn.ConfigError, match="generator.obstacles"):
        rlnn.generate_map(0, obstacles=500)


def test_generate_map_defaults_are_the_core_generators() -> None:
    """The defaults of the signature and of the stub are MapGenerator::default() (the config's
    `generator` table), each stated once more only for help() and type checkers."""
    import ast
    import inspect

    core = rlnn.resolve_config()["generator"]
    runtime = {n: p.default for n, p in inspect.signature(rlnn.generate_map).parameters.items() if p.default is not p.empty}
    stub_tree = ast.parse((Path(rlnn.__file__).parent / "_rlnn.pyi").read_text())
    (stub,) = [f for f in stub_tree.body if isinstance(f, ast.FunctionDef) and f.name == "generate_map"]
    stubbed = {a.arg: ast.literal_eval(d) for a, d in zip(stub.args.kwonlyargs, stub.args.kw_defaults) if d is not None}
    assert runtime.keys() == stubbed.keys() and runtime.keys() <= core.keys(), (runtime, stubbed)
    # The core's f32 values round to the literals' f32.
    as_f32 = {k: float(np.float32(core[k])) for k in runtime}
    assert {k: float(np.float32(v)) for k, v in runtime.items()} == as_f32
    assert {k: float(np.float32(v)) for k, v in stubbed.items()} == as_f32


def test_generalise_end_to_end(tmp_path: Path) -> None:
    from rlnn.experiments import generalise

    out = tmp_path / "gen"
    summary = run_experiment(
        generalise.main, out, ("fig_generalise.png", "generalise.csv"), "--seeds", "2", "--epochs", "3", "--steps-per-epoch", "100", "--eval-steps", "50"
    )
    with open(out / "generalise.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    maps = {"paper", *(f"generated-{s}" for s in generalise.EVAL_MAP_SEEDS)}
    assert {r["map"] for r in rows} == maps
    assert len(rows) == 2 * len(generalise.VARIANTS) * len(maps)
    # Each row is the core's greedy evaluation of that run on that map.
    row = next(r for r in rows if r["variant"] == "rlnn" and r["map"] == "paper")
    again = rlnn.evaluate(out / "runs" / "rlnn-seed0", map="paper", steps=50, seed=0)
    assert int(row["collisions"]) == again["collisions"]
    assert float(row["reward"]) == pytest.approx(again["reward"])
    # The randomised variant really trained on other maps.
    assert rlnn.Run.load(out / "runs" / "rlnn-random-seed0").config["random_map_each_epoch"] is True


def test_dynamic_end_to_end(tmp_path: Path) -> None:
    from rlnn.experiments import dynamic

    out = tmp_path / "dyn"
    argv = ["--seeds", "2", "--epochs", "3", "--steps-per-epoch", "100", "--gif-steps", "20", "--smooth", "1"]
    summary = run_experiment(dynamic.main, out, ("fig_dynamic.png", "trained.gif"), *argv)
    for world in ("warehouse", "warehouse-frozen", "office"):
        assert f"| {world} | RLNN" in summary and f"| {world} | normal RL" in summary, world
    # The frozen twin is the warehouse with nothing moving; the warehouse run saw movers.
    frozen = rlnn.Map.load(out / "warehouse-frozen.toml")
    assert len(frozen.obstacles) == len(rlnn.Map.builtin("warehouse").obstacles)
    assert rlnn.Env(out / "warehouse-frozen.toml").mover_indices == []
    run = rlnn.Run.load(out / "warehouse" / "rlnn-seed100")
    assert run.config["map"] == "warehouse" and run.epochs == 3


def test_multi_end_to_end(tmp_path: Path) -> None:
    from rlnn.experiments import multi

    out = tmp_path / "multi"
    argv = ["--seeds", "2", "--epochs", "2", "--steps-per-epoch", "40", "--gif-steps", "10", "--smooth", "1", "--out", str(out), "--quiet"]
    summary = run_experiment(multi.main, out, ("fig_multi.png", "swarm.gif"), *argv[:-3])
    for robots in (1, 2, 4, 8):
        assert f"| {robots} | shared |" in summary, robots
    assert "| 8 | independent |" in summary and "| 1 | independent |" not in summary
    run = rlnn.Run.load(out / "runs" / "independent-8-101")
    assert run.config["env"]["robots"] == 8 and run.config["learners"] == "independent"
    assert run.robots is not None and len(run.robots["robot"]) == 2 * 8
    # A second call reuses the finished runs instead of training them again.
    before = (out / "runs" / "shared-4-100" / "metrics.csv").stat().st_mtime_ns
    assert multi.main(argv) == 0
    assert (out / "runs" / "shared-4-100" / "metrics.csv").stat().st_mtime_ns == before


def test_navigation_end_to_end_and_the_same_summary_twice(tmp_path: Path) -> None:
    from rlnn.experiments import navigation

    argv = ["--seeds", "2", "--epochs", "2", "--ir-epochs", "3", "--steps-per-epoch", "100", "--episodes", "2", "--learners", "ir,lidar", "--gif-episodes", "1"]
    files = ("fig_navigation.png", "episodes.csv", "navigation.gif")
    first = run_experiment(navigation.main, tmp_path / "a", files, *argv)
    again = run_experiment(navigation.main, tmp_path / "b", files, *argv)
    wall = re.compile(r"\d+ s of wall time")
    assert wall.sub("", first) == wall.sub("", again)
    assert (tmp_path / "a" / "episodes.csv").read_bytes() == (tmp_path / "b" / "episodes.csv").read_bytes()
    for learner in ("RLNN, IR", "RLNN, LiDAR"):
        for tier in navigation.TIERS:
            assert f"| {learner} | {tier} |" in first, (learner, tier)
    with open(tmp_path / "a" / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    test_rooms = [r["name"] for r in rlnn.nav_suite() if r["split"] == "test"]
    assert len(rows) == 2 * 2 * len(test_rooms) * 2
    # Each row is the core's evaluation of that run on that room.
    mine = [r for r in rows if r["learner"] == "ir" and r["seed"] == "101" and r["room"] == test_rooms[3]]
    again_records = rlnn.evaluate_episodes(tmp_path / "a" / "runs" / "ir-101", map=test_rooms[3], episodes=2, seed=navigation.EVAL_SEED)
    assert [r["outcome"] for r in mine] == [e["outcome"] for e in again_records]
    lidar = rlnn.Run.load(tmp_path / "a" / "runs" / "lidar-100").config
    assert lidar["env"]["sensors"]["beams"] == 180 and lidar["rlnn"]["network"]["inputs"] == 183
    assert lidar["epoch_maps"] == [r["name"] for r in rlnn.nav_suite() if r["split"] == "train"]
    # The IR learner on today's defaults trains --ir-epochs, the others --epochs.
    assert lidar["epochs"] == 2 and rlnn.Run.load(tmp_path / "a" / "runs" / "ir-100").config["epochs"] == 3


def test_navigation_ir_learner_replays_more_collisions_than_the_defaults_and_the_others_do_not() -> None:
    from rlnn.experiments import navigation

    args = navigation.parse_args([])
    share = {k: rlnn.resolve_config(navigation.config_of(k, args))["rlnn"]["collision_share"] for k in navigation.LEARNERS}
    assert share["ir"] == pytest.approx(navigation.GOAL_COLLISION_SHARE) and navigation.GOAL_COLLISION_SHARE == 0.05
    # The LiDAR learner keeps the default share, the paper's learners their none.
    assert share["lidar"] == pytest.approx(rlnn.resolve_config()["rlnn"]["collision_share"]) and share["lidar"] < 0.01
    assert share["ir-paper"] == share["lidar-paper"] == 0.0
    assert [navigation.epochs_of(k, args) for k in navigation.LEARNERS] == [300, 150, 150, 150]


def test_navigation_refuses_an_unknown_learner() -> None:
    from rlnn.experiments import navigation

    with pytest.raises(SystemExit) as e:
        navigation.parse_args(["--learners", "ir,sonar"])
    assert e.value.code == 2
