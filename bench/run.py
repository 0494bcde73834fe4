"""rlnn's benchmark suite against its peers: one command, one table, docs/BENCHMARKS.md rewritten.

    .venv/bin/python bench/run.py                 # the default run (a few minutes)
    .venv/bin/python bench/run.py --quick --out /tmp/B.md   # every bench, tiny (CI smoke)

Measures in ONE run, with uniformly random actions on the ``paper`` map: env steps/s of
``rlnn.Env.step`` from Python, ``rlnn.VecEnv`` (1, 8, 64, 256 worlds), the gymnasium wrapper
(with and without the checker wrappers), a plain NumPy env of the same scene
(bench/numpy_env.py), IR-SIM headless when installed, the Rust CLI ``rlnn bench env``; the wall
time of ``rlnn train`` (RLNN and tabular, the paper run) with its peak RSS; then growth curves
(step cost vs obstacle count, training cost vs hidden size and batch size, time vs epochs) as
plots in ``<out dir>/figures``. It rewrites the section between the ``bench:peers`` markers of
``--out`` (creating the file if missing). ``--quick`` asserts nothing about timing.

This file orders the run; bench/measure.py holds rlnn's measurements, bench/peers.py the
peers' (IR-SIM, SB3), bench/lean_numpy_env.py the one-ray comparison and bench/report.py the
figures and the markdown sections. It ends by printing every speed README quotes, each beside its
peer, as this run measured it.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import lean_numpy_env  # noqa: E402
import measure  # noqa: E402
import report  # noqa: E402
import rlnn  # noqa: E402
from measure import (  # noqa: E402
    ROOT,
    bench_cli_env,
    bench_criterion,
    bench_env_py,
    bench_gym,
    bench_numpy,
    bench_vecenv,
    cli_train,
    ensure_cli,
    lattice_map,
    numpy_map,
    py_train_seconds,
    vecenv_rss_per_world,
    version_of,
)
from peers import bench_irsim, bench_sb3  # noqa: E402
from report import plot  # noqa: E402

#: The LiDAR scene of issue 33's speed goals, as bench/lidar_paper.toml sets it for rlnn.
LIDAR_CONFIG = Path(__file__).resolve().parent / "lidar_paper.toml"
LIDAR_BEAMS, LIDAR_RANGE = 180, 5.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="every bench, tiny (CI smoke; no timing asserted)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "BENCHMARKS.md"), help="markdown file to update")
    ap.add_argument("--no-build", action="store_true", help="use target/release/rlnn as it is")
    ap.add_argument("--rlnn", type=Path, default=None, help="measure this rlnn binary as it is (the tests pass their build's)")
    ap.add_argument("--max-epochs", type=int, default=2000, help="largest run of the epochs curve")
    ap.add_argument("--curve-steps", type=int, default=30_000, help="env steps of the SB3 runs and learning curves")
    ap.add_argument("--no-criterion", action="store_true", help="skip the Rust criterion benches")
    a = ap.parse_args(argv)
    q = a.quick
    measure.REPEATS = 1 if q else 3
    t_start = time.perf_counter()
    out_md = Path(a.out)
    fig_dir = out_md.parent / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    if a.rlnn is not None:
        measure.RLNN_BIN = a.rlnn
    build = f"{a.rlnn} as given (--rlnn)" if a.rlnn else "target/release/rlnn as found (--no-build)" if a.no_build else ensure_cli(q)
    rng = np.random.default_rng(0)
    N = 2_000 if q else 200_000
    actions = rng.integers(0, 5, size=N + 1)
    res = report.Results(quick=q, build=build)
    rows, notes = res.rows, res.notes

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - t_start:6.1f}s] {msg}", flush=True)

    res.load_start = os.getloadavg()[0]
    crit = res.crit = [] if q or a.no_criterion else bench_criterion(notes)
    if crit:
        log(f"criterion {crit}")
    tmp = Path(tempfile.mkdtemp(prefix="rlnn-bench-"))
    try:
        # ---- env stepping, same scene, random actions
        n_np = 300 if q else 20_000
        r_np = res.r_np = bench_numpy(n_np, actions)
        log(f"numpy env {r_np:.0f}/s")
        r_cli = res.r_cli = bench_cli_env(20_000 if q else 3_000_000)
        rows.append(("Rust core, `rlnn bench env --json`", r_cli, "CLI, one core"))
        log(f"cli {r_cli:.0f}/s")
        r = res.r_env_py = bench_env_py(N, actions)
        rows.append(("`rlnn.Env.step` from Python", r, "one call per step"))
        log(f"Env.step {r:.0f}/s")
        for w in (1, 8, 64, 256):
            calls = max(20, (N // 4) // w) if q else max(200, (2 * N) // w)
            r = bench_vecenv(w, calls, rng)
            if w == 64:
                res.r_vec64 = r
            rows.append((f"`rlnn.VecEnv`, {w} world{'s' if w > 1 else ''}", r, "worlds x calls/s"))
            log(f"VecEnv {w} {r:.0f}/s")
        n_gym = N // 2
        for checker in (True, False):
            r = bench_gym(n_gym, actions, checker)
            label = "with checker wrappers" if checker else "`disable_env_checker=True`"
            rows.append((f"`gymnasium.make(\"rlnn/ObstacleAvoidance-v0\")`, {label}", r, "TimeLimit + OrderEnforcing" + (" + PassiveEnvChecker" if checker else "")))
            log(f"gym checker={checker} {r:.0f}/s")
        rows.append(("NumPy env (bench/numpy_env.py)", r_np, "analytic rays, vectorised over obstacles"))
        r_ir = None
        try:
            r_ir = res.r_ir = bench_irsim(100 if q else 3_000, actions, tmp)
        except Exception as e:  # IR-SIM's API moves between releases: report, do not fail the suite
            notes.append(f"IR-SIM failed: {type(e).__name__}: {e}")
        if r_ir is None and not any(n.startswith("IR-SIM") for n in notes):
            notes.append("IR-SIM is not installed (`pip install ir-sim`); not run.")
        rows.append((f"IR-SIM {version_of('ir-sim') or ''} headless (`display=False`)".replace("  ", " "), r_ir, "8-beam lidar, diff drive, `collision_mode: stop` + reset"))
        log(f"irsim {r_ir}")

        # ---- the issue-33 LiDAR scene: 180 beams over 360 degrees reaching 5 m, both sides
        r = res.r_lidar = bench_cli_env(20_000 if q else 1_000_000, config=LIDAR_CONFIG)
        rows.append(("Rust core, 180-beam 5 m LiDAR (`--config bench/lidar_paper.toml`)", r, "CLI, one core"))
        log(f"cli lidar {r:.0f}/s")
        try:
            res.r_ir_lidar = bench_irsim(100 if q else 1_000, actions, tmp, beams=LIDAR_BEAMS, range_max=LIDAR_RANGE)
        except Exception as e:  # as above
            notes.append(f"IR-SIM (LiDAR scene) failed: {type(e).__name__}: {e}")
        rows.append((f"IR-SIM {version_of('ir-sim') or ''}, the same LiDAR".replace("  ", " "), res.r_ir_lidar, "180-beam `lidar2d`, 5 m"))
        log(f"irsim lidar {res.r_ir_lidar}")

        # ---- training (CLI)
        tr_args = ["--epochs", "3", "--steps-per-epoch", "200"] if q else []
        steps_total = 600 if q else 500 * 1000
        t_rlnn, rss_rlnn = cli_train(tmp, tr_args)
        res.t_rlnn, res.steps_total = t_rlnn, steps_total
        t_tab, rss_tab = cli_train(tmp, tr_args + ["--algo", "tabular"])
        rows.append(("`rlnn train` (RLNN, paper run: batch 32, one update per step)", steps_total / t_rlnn, f"{t_rlnn:.2f} s wall, peak RSS {rss_rlnn / 1024:.1f} MiB"))
        rows.append(("`rlnn train --algo tabular`", steps_total / t_tab, f"{t_tab:.2f} s wall, peak RSS {rss_tab / 1024:.1f} MiB"))
        log(f"train rlnn {t_rlnn:.2f}s tabular {t_tab:.2f}s")
        sb3_steps = 1_000 if q else a.curve_steps
        sb3 = bench_sb3(sb3_steps, notes)
        r_sb3 = res.r_sb3 = sb3[0] if sb3 else None
        curves = None
        if sb3 is not None:
            rows.append(("SB3 DQN on `rlnn/ObstacleAvoidance-v0` (`net_arch=[16]`, sigmoid, batch 32, `train_freq=1`)", r_sb3,
                         f"{sb3_steps:,} steps, torch on 1 thread; `rlnn train` is {(steps_total / t_rlnn) / r_sb3:,.0f}x"))
            sb3_b = bench_sb3(sb3_steps, notes, exploration="boltzmann")
            assert sb3_b is not None
            rows.append(("SB3 DQN, the same with rlnn's Boltzmann exploration", sb3_b[0],
                         f"{sb3_steps:,} steps; `rlnn train` is {(steps_total / t_rlnn) / sb3_b[0]:,.0f}x"))
            # Learning at equal env steps: collisions per 1000 steps, rlnn (defaults) vs SB3.
            curve_rlnn = [int(c) for c in rlnn.train(epochs=sb3_steps // 1000, steps_per_epoch=1000, checkpoint_every=0, progress=False).metrics["collisions"]]
            ks = list(range(1, len(sb3[1]) + 1))
            curves = res.curves = (ks, curve_rlnn[: len(ks)], sb3[1], sb3_b[1])
            plot(fig_dir / "bench_learning_curves.png", ks,
                 {"rlnn train (RLNN, defaults)": curves[1], "SB3 DQN (same net, epsilon-greedy)": curves[2], "SB3 DQN (same net, rlnn's Boltzmann)": curves[3]},
                 "thousands of env steps", "collisions per 1000 steps", "Learning at equal env steps", logx=False, logy=False)
        log(f"sb3 {r_sb3}")
        res.per_world_n = 64 if q else 4096
        per_world = res.per_world = vecenv_rss_per_world(res.per_world_n)
        log(f"VecEnv RSS/world {per_world:.1f} KiB")
        res.lean = lean_numpy_env.measure(measure.RLNN_BIN, 500 if q else 50_000, measure.REPEATS)
        log(f"one ray per sensor: {res.lean.ratio:,.0f}x the lean NumPy env")

        # ---- growth
        counts = res.counts = [10, 100] if q else [10, 100, 1_000, 10_000]
        g_rust, g_np = res.g_rust, res.g_np
        for n in counts:
            m = lattice_map(n)
            p = tmp / f"lattice{n}.toml"
            p.write_text(m.to_toml())
            g_rust.append(1e9 / bench_cli_env(20_000 if q else 1_000_000, str(p)))
            g_np.append(1e9 / bench_numpy(100 if q else max(50, 200_000 // n), actions, numpy_map(m)))
            log(f"obstacles {n}: rust {g_rust[-1]:.0f} ns numpy {g_np[-1]:.0f} ns")
        plot(fig_dir / "bench_step_vs_obstacles.png", counts, {"rlnn (Rust, `rlnn bench env`)": g_rust, "NumPy env": g_np},
             "obstacles (lattice map)", "ns per env step", "Step cost against obstacle count")

        ep, sp = res.ep, res.sp = (1, 100) if q else (4, 1000)
        py_train_seconds(tmp, {}, 1, 100)  # warm up
        hidden = res.hidden = [16, 32] if q else [16, 32, 64, 128, 256]
        g_hidden = res.g_hidden = [py_train_seconds(tmp, {"rlnn": {"network": {"hidden": h}}}, ep, sp) * 1e6 / (ep * sp) for h in hidden]
        log(f"hidden {dict(zip(hidden, [round(x, 2) for x in g_hidden]))} us/step")
        batches = res.batches = [1, 32] if q else [1, 4, 16, 32, 64, 128, 256]
        g_batch = res.g_batch = [py_train_seconds(tmp, {"rlnn": {"batch_size": b}}, ep, sp) * 1e6 / (ep * sp) for b in batches]
        log(f"batch {dict(zip(batches, [round(x, 2) for x in g_batch]))} us/step")
        plot(fig_dir / "bench_train_vs_hidden.png", hidden, {"RLNN, batch 32": g_hidden}, "hidden units", "us per env step (with update)", "Training cost against hidden-layer size")
        plot(fig_dir / "bench_train_vs_batch.png", batches, {"RLNN, hidden 16": g_batch}, "batch size", "us per env step (with update)", "Training cost against batch size")

        epochs = res.epochs = [2, 4] if q else [e for e in (50, 100, 200, 500, 1000, 2000) if e <= a.max_epochs]
        sp_e = res.sp_e = 100 if q else 1000
        g_epochs = res.g_epochs = [cli_train(tmp, ["--epochs", str(e), "--steps-per-epoch", str(sp_e), "--checkpoint-every", "0"])[0] for e in epochs]
        log(f"epochs {dict(zip(epochs, [round(x, 2) for x in g_epochs]))} s")
        plot(fig_dir / "bench_time_vs_epochs.png", epochs, {"rlnn train (RLNN)": g_epochs}, "epochs (x1000 steps)", "wall seconds", "Total time against epochs", logx=False, logy=False)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    res.total = time.perf_counter() - t_start
    res.repeats, res.spread = measure.REPEATS, measure.SPREAD
    print("\n".join(report.table(res)))
    print("\n".join(report.readme_figures(res)))
    report.write(out_md, report.section(res))
    lean_numpy_env.write(out_md, lean_numpy_env.section(res.lean))
    print(f"wrote {out_md} and {fig_dir}/bench_*.png in {res.total:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
