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
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

import gymnasium  # noqa: E402
import rlnn  # noqa: E402
from numpy_env import NumpyObstacleAvoidanceEnv  # noqa: E402

BEGIN, END = "<!-- bench:peers:start -->", "<!-- bench:peers:end -->"
RLNN_BIN = ROOT / "target" / "release" / "rlnn"


# --- helpers -------------------------------------------------------------------------------
#: Timed repeats of each stepping bench; the best is reported (the default run sets 3: on a
#: shared, oversubscribed machine a thread pool's worker can be descheduled for a whole call).
REPEATS = 1
SPREAD: dict[str, tuple[float, float]] = {}


def timed_rate(step: Callable[[int], None], n: int, per_call: int = 1, name: str = "") -> float:
    """Env steps/s of calling ``step(i)`` for i in range(n), best of REPEATS; ``per_call`` env
    steps per call. The worst and best rates go to SPREAD[name]."""
    step(0)  # warm up (first-call allocation, lazy imports)
    rates = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        for i in range(n):
            step(i)
        rates.append(n * per_call / (time.perf_counter() - t))
    if name:
        SPREAD[name] = (min(rates), max(rates))
    return max(rates)


def run_child_rss(cmd: list[str]) -> tuple[float, int, str]:
    """Run a child: (wall seconds, peak RSS in KiB, stdout). The RSS comes from /usr/bin/time,
    a small fresh process, because a child forked from this (large) Python process inherits
    its resident size into ru_maxrss; without /usr/bin/time the RSS is reported as 0."""
    with tempfile.TemporaryDirectory() as d:
        rss_file = Path(d) / "rss"
        timer = ["/usr/bin/time", "-f", "%M", "-o", str(rss_file)] if Path("/usr/bin/time").exists() else []
        t = time.perf_counter()
        p = subprocess.run(timer + cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()[-400:]}")
        rss = int(rss_file.read_text().split()[-1]) if timer else 0
        return wall, rss, p.stdout


def lattice_map(n: int) -> rlnn.Map:
    """n obstacles, discs (r 0.3) and boxes (0.5 m) alternating every 1.4 m: the paper map's
    density at any size (as the criterion bench's lattice maps)."""
    k = max(1, math.ceil(math.sqrt(n)))
    size = 1.4 * (k + 1)
    obstacles: list[dict[str, Any]] = []
    for idx in range(n):
        i, j = divmod(idx, k)
        c = [1.4 * (i + 1), 1.4 * (j + 1)]
        if idx % 2 == 0:
            obstacles.append({"shape": "circle", "center": c, "radius": 0.3})
        else:
            obstacles.append({"shape": "box", "center": c, "half_extents": [0.25, 0.25], "angle": 0.0})
    return rlnn.Map.from_dict(
        {
            "name": f"lattice{n}",
            "arena": {"width": size, "height": size, "wall_thickness": 0.1},
            "start": {"x": 0.7, "y": 0.7, "theta": 0.0},
            "obstacles": obstacles,
        }
    )


def numpy_map(m: rlnn.Map) -> dict[str, Any]:
    return {"width": m.width, "height": m.height, "start": m.start, "obstacles": m.obstacles}


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def version_of(mod: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(mod)
    except Exception:
        return None


# --- env stepping ---------------------------------------------------------------------------
def bench_env_py(n: int, actions: np.ndarray) -> float:
    env = rlnn.Env("paper", seed=0)
    acts = actions.tolist()
    return timed_rate(lambda i: env.step(acts[i]), n)


def bench_vecenv(worlds: int, calls: int, rng: np.random.Generator) -> float:
    v = rlnn.VecEnv(worlds, "paper", seed=0)
    acts = rng.integers(0, 5, size=(calls + 1, worlds), dtype=np.int64)
    return timed_rate(lambda i: v.step(acts[i]), calls, per_call=worlds, name=f"VecEnv {worlds}")


def bench_gym(n: int, actions: np.ndarray, checker: bool) -> float:
    env = gymnasium.make("rlnn/ObstacleAvoidance-v0", disable_env_checker=not checker)
    env.reset(seed=0)
    acts = actions.tolist()

    def step(i: int) -> None:
        _, _, term, trunc, _ = env.step(acts[i])
        if term or trunc:
            env.reset()

    return timed_rate(step, n)


def bench_numpy(n: int, actions: np.ndarray, map_dict: dict[str, Any] | None = None) -> float:
    env = NumpyObstacleAvoidanceEnv(map_dict)
    env.reset(seed=0)
    acts = actions.tolist()

    def step(i: int) -> None:
        _, _, term, trunc, _ = env.step(acts[i])
        if term or trunc:
            env.reset()

    return timed_rate(step, n)


IRSIM_YAML = """world:
  height: {h}
  width: {w}
  step_time: 0.1
  sample_time: 0.1
  offset: [0, 0]
  collision_mode: 'stop'
robot:
  - kinematics: {{name: 'diff'}}
    shape: {{name: 'circle', radius: 0.25}}
    state: [{sx}, {sy}, {st}]
    vel_min: [-1, -2]
    vel_max: [1, 2]
    goal: [{gx}, {gy}, 0]
    sensors:
      - name: 'lidar2d'
        range_min: 0
        range_max: 1.05
        angle_range: 6.2832
        number: 8
obstacle:
{obstacles}
"""


def irsim_world(path: Path) -> None:
    """The paper map as an IR-SIM world: circles as circles, everything else (and the four
    walls) as polygons; a diff-drive disc robot with an 8-beam 360-degree lidar reaching
    0.8 m past its 0.25 m body."""
    from numpy_env import obstacle_polygons

    m = rlnn.load_map("paper")
    discs, polys = obstacle_polygons(m.obstacles)
    w, h, t = m.width, m.height, 0.1
    polys = list(polys) + [
        np.array([[-t, -t], [w + t, -t], [w + t, 0], [-t, 0]]),
        np.array([[-t, h], [w + t, h], [w + t, h + t], [-t, h + t]]),
        np.array([[-t, 0], [0, 0], [0, h], [-t, h]]),
        np.array([[w, 0], [w + t, 0], [w + t, h], [w, h]]),
    ]
    lines = []
    for x, y, r in discs:
        lines.append(f"  - shape: {{name: 'circle', radius: {r}}}\n    state: [{x}, {y}, 0]")
    for p in polys:
        verts = ", ".join(f"[{a:.4f}, {b:.4f}]" for a, b in p)
        lines.append(f"  - shape: {{name: 'polygon', vertices: [{verts}]}}\n    state: [0, 0, 0]")
    sx, sy, st = m.start
    path.write_text(
        IRSIM_YAML.format(h=h, w=w, sx=sx, sy=sy, st=st, gx=w - 1, gy=h - 1, obstacles="\n".join(lines))
    )


def bench_irsim(n: int, actions: np.ndarray, workdir: Path) -> float | None:
    try:
        import irsim
    except ImportError:
        return None
    import logging

    logging.disable(logging.WARNING)
    try:
        from loguru import logger

        logger.remove()
    except Exception:
        pass
    world = workdir / "irsim_paper.yaml"
    irsim_world(world)
    env = irsim.make(str(world), display=False)
    # The five actions as body velocities (v m/s, w rad/s), the same as rlnn's wheel speeds.
    vw = [np.array([[0.5], [0.0]]), np.array([[0.375], [-0.714]]), np.array([[0.375], [0.714]]),
          np.array([[0.0], [-1.429]]), np.array([[0.0], [1.429]])]
    acts = actions.tolist()

    def step(i: int) -> None:
        env.step(vw[acts[i]])
        env.get_lidar_scan()
        if env.done():
            env.reset()

    return timed_rate(step, n)


def bench_cli_env(steps: int, map_path: str = "paper") -> float:
    _, _, out = run_child_rss([str(RLNN_BIN), "bench", "env", "--json", "--steps", str(steps), "--map", map_path])
    return float(json.loads(out)["steps_per_s"])


def ensure_cli(quick: bool) -> str:
    """Build the CLI; fall back to an existing binary if the build fails (say so)."""
    if shutil.which("cargo"):
        r = subprocess.run(["cargo", "build", "--release", "-p", "rlnn-cli"], cwd=ROOT, capture_output=True, text=True)
        if r.returncode == 0:
            return "built now"
        if RLNN_BIN.exists():
            return "cargo build failed; used the existing target/release/rlnn"
        raise RuntimeError("cargo build --release -p rlnn-cli failed:\n" + r.stderr[-2000:])
    if RLNN_BIN.exists():
        return "no cargo; used the existing target/release/rlnn"
    raise RuntimeError("no cargo and no target/release/rlnn")


# --- training -------------------------------------------------------------------------------
def cli_train(tmp: Path, args: list[str]) -> tuple[float, int]:
    out = tmp / f"run{len(list(tmp.iterdir()))}"
    wall, rss, _ = run_child_rss([str(RLNN_BIN), "train", "--quiet", "--overwrite", "--out", str(out), *args])
    return wall, rss


def py_train_seconds(tmp: Path, config: dict[str, Any], epochs: int, steps: int) -> float:
    t = time.perf_counter()
    rlnn.train(config, epochs=epochs, steps_per_epoch=steps, checkpoint_every=0, progress=False)
    return time.perf_counter() - t


def bench_sb3(steps: int, notes: list[str], exploration: str = "epsilon", seed: int = 0) -> tuple[float, list[int]] | None:
    """Env steps/s of Stable-Baselines3 DQN with the paper's network on rlnn's gymnasium env,
    and its collisions per 1000 steps (torch and stable-baselines3 are optional; a note says
    when they are missing). ``exploration``: ``"epsilon"`` (SB3's default epsilon-greedy
    schedule) or ``"boltzmann"`` (rlnn's: softmax of Q / T, T = max(0.001, 0.2 * 0.97^epoch)
    with 1000-step epochs), so the learners can be compared with the same exploration. ``seed``
    seeds SB3 (its networks, replay sampling, the env) and the Boltzmann draws."""
    try:
        import torch
        from stable_baselines3 import DQN
        from stable_baselines3.common.callbacks import BaseCallback
    except ImportError:
        if not any(n.startswith("torch") for n in notes):
            notes.append("torch / stable-baselines3 not installed: SB3 DQN not run (optional).")
        return None

    class Collisions(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.per_1000: list[int] = []
            self.count = 0

        def _on_step(self) -> bool:
            self.count += int(self.locals["infos"][0]["collided"])
            if self.num_timesteps % 1000 == 0:
                self.per_1000.append(self.count)
                self.count = 0
            return True

    class BoltzmannDQN(DQN):
        """DQN acting by rlnn's Boltzmann rule instead of epsilon-greedy."""

        def _sample_action(self, learning_starts, action_noise=None, n_envs=1):  # type: ignore[no-untyped-def]
            t = max(0.001, 0.2 * 0.97 ** (self.num_timesteps // 1000))
            with torch.no_grad():
                obs = self.policy.obs_to_tensor(self._last_obs)[0]
                p = torch.softmax(self.q_net(obs) / t, dim=1).cpu().numpy().astype(np.float64)
            p /= p.sum(axis=1, keepdims=True)
            action = np.array([self._rng.choice(p.shape[1], p=row) for row in p])
            return action, action

    torch.set_num_threads(1)  # one core, as `rlnn train`
    env = gymnasium.make("rlnn/ObstacleAvoidance-v0")
    cls = BoltzmannDQN if exploration == "boltzmann" else DQN
    model = cls(
        "MlpPolicy", env, policy_kwargs={"net_arch": [16], "activation_fn": torch.nn.Sigmoid},
        batch_size=32, train_freq=1, gradient_steps=1, learning_starts=32, buffer_size=100_000,
        learning_rate=0.02, gamma=0.95, seed=seed, device="cpu", verbose=0,
    )
    model._rng = np.random.default_rng(seed)  # type: ignore[attr-defined]
    cb = Collisions()
    t = time.perf_counter()
    model.learn(total_timesteps=steps, callback=cb)
    return steps / (time.perf_counter() - t), cb.per_1000


def bench_criterion(notes: list[str]) -> list[tuple[str, str]]:
    """The Rust criterion benches (env_step, train_step) at short measurement times: each
    bench's name and its median time as criterion prints it."""
    if not shutil.which("cargo"):
        notes.append("cargo not found: criterion benches not run.")
        return []
    out: list[tuple[str, str]] = []
    for bench in ("env_step", "train_step"):
        proc = subprocess.run(
            ["cargo", "bench", "-q", "-p", "rlnn-core", "--bench", bench, "--", "--warm-up-time", "1", "--measurement-time", "2"],
            cwd=ROOT, capture_output=True, text=True,
        )
        if proc.returncode != 0:
            notes.append(f"criterion bench {bench} failed: {proc.stderr.strip().splitlines()[-1:]}")
            continue
        # `name   time: [lo median hi]`, or a long name on its own line before its `time:` line.
        name = None
        for line in proc.stdout.splitlines():
            t = re.search(r"time:\s*\[\S+ \S+ (\S+ \S+) \S+ \S+\]", line)
            if t:
                label = line.split("time:")[0].strip() or name
                if label:
                    out.append((label, t.group(1)))
                name = None
            elif line and not line[0].isspace() and not line.startswith(("Benchmarking", "Found", "Gnuplot", "WARNING")):
                name = line.strip()
    return out


def vecenv_rss_per_world(n: int) -> float:
    """KiB per world: peak RSS of a child holding VecEnv(n) minus one holding VecEnv(1)."""
    code = "import sys, rlnn; v = rlnn.VecEnv(int(sys.argv[1]), 'paper', seed=0)"
    _, r1, _ = run_child_rss([sys.executable, "-c", code, "1"])
    _, rn, _ = run_child_rss([sys.executable, "-c", code, str(n)])
    return (rn - r1) / (n - 1)


# --- plots ----------------------------------------------------------------------------------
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


# --- main -----------------------------------------------------------------------------------
def fmt_rate(r: float | None) -> str:
    if r is None:
        return "not run"
    if r >= 1e6:
        return f"{r / 1e6:.2f} M"
    if r >= 1e3:
        return f"{r / 1e3:.1f} k"
    return f"{r:.0f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="every bench, tiny (CI smoke; no timing asserted)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "BENCHMARKS.md"), help="markdown file to update")
    ap.add_argument("--no-build", action="store_true", help="use target/release/rlnn as it is")
    ap.add_argument("--max-epochs", type=int, default=2000, help="largest run of the epochs curve")
    ap.add_argument("--curve-steps", type=int, default=30_000, help="env steps of the SB3 runs and learning curves")
    ap.add_argument("--no-criterion", action="store_true", help="skip the Rust criterion benches")
    a = ap.parse_args(argv)
    q = a.quick
    global REPEATS
    REPEATS = 1 if q else 3
    t_start = time.perf_counter()
    out_md = Path(a.out)
    fig_dir = out_md.parent / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    build = "target/release/rlnn as found (--no-build)" if a.no_build else ensure_cli(q)
    rng = np.random.default_rng(0)
    N = 2_000 if q else 200_000
    actions = rng.integers(0, 5, size=N + 1)
    rows: list[tuple[str, float | None, str]] = []  # (system, steps/s, how)
    notes: list[str] = []

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - t_start:6.1f}s] {msg}", flush=True)

    load_start = os.getloadavg()[0]
    crit = [] if q or a.no_criterion else bench_criterion(notes)
    if crit:
        log(f"criterion {crit}")
    tmp = Path(tempfile.mkdtemp(prefix="rlnn-bench-"))
    try:
        # ---- env stepping, same scene, random actions
        n_np = 300 if q else 20_000
        r_np = bench_numpy(n_np, actions)
        log(f"numpy env {r_np:.0f}/s")
        r_cli = bench_cli_env(20_000 if q else 3_000_000)
        rows.append(("Rust core, `rlnn bench env --json`", r_cli, "CLI, one core"))
        log(f"cli {r_cli:.0f}/s")
        r = bench_env_py(N, actions)
        rows.append(("`rlnn.Env.step` from Python", r, "one call per step"))
        log(f"Env.step {r:.0f}/s")
        for w in (1, 8, 64, 256):
            calls = max(20, (N // 4) // w) if q else max(200, (2 * N) // w)
            r = bench_vecenv(w, calls, rng)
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
            r_ir = bench_irsim(100 if q else 3_000, actions, tmp)
        except Exception as e:  # IR-SIM's API moves between releases: report, do not fail the suite
            notes.append(f"IR-SIM failed: {type(e).__name__}: {e}")
        if r_ir is None and not any(n.startswith("IR-SIM") for n in notes):
            notes.append("IR-SIM is not installed (`pip install ir-sim`); not run.")
        rows.append((f"IR-SIM {version_of('ir-sim') or ''} headless (`display=False`)".replace("  ", " "), r_ir, "8-beam lidar, diff drive, `collision_mode: stop` + reset"))
        log(f"irsim {r_ir}")

        # ---- training (CLI)
        tr_args = ["--epochs", "3", "--steps-per-epoch", "200"] if q else []
        steps_total = 600 if q else 500 * 1000
        t_rlnn, rss_rlnn = cli_train(tmp, tr_args)
        t_tab, rss_tab = cli_train(tmp, tr_args + ["--algo", "tabular"])
        rows.append(("`rlnn train` (RLNN, paper run: batch 32, one update per step)", steps_total / t_rlnn, f"{t_rlnn:.2f} s wall, peak RSS {rss_rlnn / 1024:.1f} MiB"))
        rows.append(("`rlnn train --algo tabular`", steps_total / t_tab, f"{t_tab:.2f} s wall, peak RSS {rss_tab / 1024:.1f} MiB"))
        log(f"train rlnn {t_rlnn:.2f}s tabular {t_tab:.2f}s")
        sb3_steps = 1_000 if q else a.curve_steps
        sb3 = bench_sb3(sb3_steps, notes)
        r_sb3 = sb3[0] if sb3 else None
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
            curves = (ks, curve_rlnn[: len(ks)], sb3[1], sb3_b[1])
            plot(fig_dir / "bench_learning_curves.png", ks,
                 {"rlnn train (RLNN, defaults)": curves[1], "SB3 DQN (same net, epsilon-greedy)": curves[2], "SB3 DQN (same net, rlnn's Boltzmann)": curves[3]},
                 "thousands of env steps", "collisions per 1000 steps", "Learning at equal env steps", logx=False, logy=False)
        log(f"sb3 {r_sb3}")
        per_world = vecenv_rss_per_world(64 if q else 4096)
        log(f"VecEnv RSS/world {per_world:.1f} KiB")

        # ---- growth
        counts = [10, 100] if q else [10, 100, 1_000, 10_000]
        g_rust, g_np = [], []
        for n in counts:
            m = lattice_map(n)
            p = tmp / f"lattice{n}.toml"
            p.write_text(m.to_toml())
            g_rust.append(1e9 / bench_cli_env(20_000 if q else 1_000_000, str(p)))
            g_np.append(1e9 / bench_numpy(100 if q else max(50, 200_000 // n), actions, numpy_map(m)))
            log(f"obstacles {n}: rust {g_rust[-1]:.0f} ns numpy {g_np[-1]:.0f} ns")
        plot(fig_dir / "bench_step_vs_obstacles.png", counts, {"rlnn (Rust, `rlnn bench env`)": g_rust, "NumPy env": g_np},
             "obstacles (lattice map)", "ns per env step", "Step cost against obstacle count")

        ep, sp = (1, 100) if q else (4, 1000)
        py_train_seconds(tmp, {}, 1, 100)  # warm up
        hidden = [16, 32] if q else [16, 32, 64, 128, 256]
        g_hidden = [py_train_seconds(tmp, {"rlnn": {"network": {"hidden": h}}}, ep, sp) * 1e6 / (ep * sp) for h in hidden]
        log(f"hidden {dict(zip(hidden, [round(x, 2) for x in g_hidden]))} us/step")
        batches = [1, 32] if q else [1, 4, 16, 32, 64, 128, 256]
        g_batch = [py_train_seconds(tmp, {"rlnn": {"batch_size": b}}, ep, sp) * 1e6 / (ep * sp) for b in batches]
        log(f"batch {dict(zip(batches, [round(x, 2) for x in g_batch]))} us/step")
        plot(fig_dir / "bench_train_vs_hidden.png", hidden, {"RLNN, batch 32": g_hidden}, "hidden units", "us per env step (with update)", "Training cost against hidden-layer size")
        plot(fig_dir / "bench_train_vs_batch.png", batches, {"RLNN, hidden 16": g_batch}, "batch size", "us per env step (with update)", "Training cost against batch size")

        epochs = [2, 4] if q else [e for e in (50, 100, 200, 500, 1000, 2000) if e <= a.max_epochs]
        sp_e = 100 if q else 1000
        g_epochs = [cli_train(tmp, ["--epochs", str(e), "--steps-per-epoch", str(sp_e), "--checkpoint-every", "0"])[0] for e in epochs]
        log(f"epochs {dict(zip(epochs, [round(x, 2) for x in g_epochs]))} s")
        plot(fig_dir / "bench_time_vs_epochs.png", epochs, {"rlnn train (RLNN)": g_epochs}, "epochs (x1000 steps)", "wall seconds", "Total time against epochs", logx=False, logy=False)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    total = time.perf_counter() - t_start
    # ---- table
    table = ["| system | env steps/s | x NumPy env | how |", "|---|---|---|---|"]
    for name, r, how in rows:
        ratio = "" if r is None else f"{r / r_np:,.1f}x"
        table.append(f"| {name} | {fmt_rate(r)} | {ratio} | {how} |")
    print("\n".join(table))
    ir_ratio = f"{r_cli / r_ir:,.0f}x" if r_ir else "n/a"
    today = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    cores = os.cpu_count()
    vers = (
        f"rlnn {rlnn.__version__}, Python {platform.python_version()}, NumPy {np.__version__}, "
        f"gymnasium {gymnasium.__version__}, IR-SIM {version_of('ir-sim') or 'not installed'}, "
        f"{subprocess.run(['rustc', '--version'], capture_output=True, text=True).stdout.strip() if shutil.which('rustc') else 'rustc ?'}"
    )

    def row(xs, ys, unit, digits=0):
        return " | ".join(f"{x:,}: {y:,.{digits}f} {unit}" for x, y in zip(xs, ys))

    sec = [
        BEGIN,
        "## Peers, measured side by side" + (" (QUICK RUN: tiny sizes, numbers meaningless)" if q else ""),
        "",
        f"`.venv/bin/python bench/run.py{' --quick' if q else ''}` on {cores} cores of an `{cpu_model()}`, {today}; {vers}. "
        f"CLI: {build}. Suite wall time {total:.0f} s.",
        "",
        "Uniformly random actions on the `paper` map, the same scene in every system; each ratio is "
        "to the NumPy env measured in the same run. The NumPy env (bench/numpy_env.py) reproduces "
        "rlnn's scene and rules (its readings match `rlnn.Env` to 3e-5 and its collisions exactly "
        "along a 3,000-step random walk); IR-SIM runs the same obstacles with a diff-drive disc robot "
        "and an 8-beam lidar of the same reach (its lidar is a 360-degree fan, not rlnn's bearings).",
        "",
        *table,
        "",
        f"Rust core over IR-SIM: {ir_ratio}. `VecEnv` memory: {per_world:.1f} KiB of peak RSS per world "
        f"(a child holding {64 if q else 4096} worlds against one holding 1).",
        "",
        "Each stepping figure is the best of " + str(REPEATS) + " timed repeats; `VecEnv` worst..best: "
        + "; ".join(f"{k.split()[1]} worlds {fmt_rate(lo)}..{fmt_rate(hi)}" for k, (lo, hi) in SPREAD.items())
        + f". Load average (1 min) at the start of the run: {load_start:.1f}, at the end: {os.getloadavg()[0]:.1f}.",
        "",
        *[f"- {n}" for n in notes],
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
        f"`rlnn bench env --map`, ns/step): {row(counts, g_rust, 'ns')}. NumPy env: {row(counts, g_np, 'ns')}. "
        "![step vs obstacles](figures/bench_step_vs_obstacles.png)",
        "",
        f"Training cost, `rlnn.train` with {ep} epochs x {sp} steps, us per env step including its update: "
        f"hidden size {row(hidden, g_hidden, 'us', 2)}; batch size {row(batches, g_batch, 'us', 2)}. "
        "![train vs hidden](figures/bench_train_vs_hidden.png) ![train vs batch](figures/bench_train_vs_batch.png)",
        "",
        f"Total time against epochs (`rlnn train --epochs E --steps-per-epoch {sp_e} --checkpoint-every 0`): "
        f"{row(epochs, g_epochs, 's', 2)}. ![time vs epochs](figures/bench_time_vs_epochs.png)",
        END,
    ]
    text = out_md.read_text() if out_md.exists() else "# Benchmarks\n"
    block = "\n".join(sec)
    if BEGIN in text and END in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    elif "## Not measured yet" in text:
        text = re.sub(r"## Not measured yet.*?(?=\n## |\Z)", lambda _: block + "\n", text, flags=re.S)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    out_md.write_text(text)
    print(f"wrote {out_md} and {fig_dir}/bench_*.png in {total:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
