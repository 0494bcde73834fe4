"""The least obstacle-avoidance env a user would write in NumPy: a disc robot, 8 single analytic
rays, discs and the four arena walls, nothing else (no gymnasium, no cones, no polygons). The
lean speed PEER of `rlnn bench env --config` at one ray per sensor, not part of the product.

    .venv/bin/python bench/lean_numpy_env.py            # measures both, prints the ratio
    .venv/bin/python bench/lean_numpy_env.py --out docs/BENCHMARKS.md   # and rewrites its section

The scene is the `paper` map with every obstacle replaced by its bounding disc (so both sides
step the same discs and walls): rlnn steps it from a map TOML written here, at
`[env.sensors] beam_rays = 1`. The robot and its five moves are rlnn's defaults, as in
bench/numpy_env.py; a collision (disc overlap) puts the robot back at its start.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

import rlnn  # noqa: E402
from numpy_env import ANGLES_DEG, DT, RADIUS, RANGE, WHEEL_RADIUS, WHEEL_SPEEDS, WHEELBASE  # noqa: E402

BEGIN, END = "<!-- bench:lean:start -->", "<!-- bench:lean:end -->"


class LeanEnv:
    """Discs ``(n, 3)`` of x, y, r in a ``width`` x ``height`` walled room."""

    def __init__(self, discs: np.ndarray, width: float, height: float, start: tuple[float, float, float]) -> None:
        self.centres, self.radii = discs[:, :2], discs[:, 2]
        self.width, self.height = width, height
        self.start = np.array(start, float)
        self.bearings = np.radians(np.array(ANGLES_DEG))
        self.pose = self.start.copy()

    def sense(self) -> np.ndarray:
        x, y, th = self.pose
        ang = th + self.bearings
        dx, dy = np.cos(ang), np.sin(ang)
        with np.errstate(divide="ignore"):
            tx = np.where(dx > 0, (self.width - x) / dx, np.where(dx < 0, -x / dx, np.inf))
            ty = np.where(dy > 0, (self.height - y) / dy, np.where(dy < 0, -y / dy, np.inf))
        hit = np.minimum(tx, ty)
        oc = np.array([x, y]) - self.centres
        b = dx[:, None] * oc[:, 0] + dy[:, None] * oc[:, 1]
        disc = b * b - ((oc**2).sum(axis=1) - self.radii**2)
        with np.errstate(invalid="ignore"):
            t = -b - np.sqrt(disc)
        hit = np.minimum(hit, np.where((disc >= 0) & (t >= 0), t, np.inf).min(axis=1))
        return np.clip(hit - RADIUS, 0.0, RANGE) / RANGE

    def step(self, action: int) -> tuple[np.ndarray, bool]:
        left, right = WHEEL_SPEEDS[action]
        v = (left + right) * WHEEL_RADIUS * 0.5
        w = (right - left) * WHEEL_RADIUS / WHEELBASE
        x, y, th = self.pose
        if w == 0.0:
            nx, ny = x + v * DT * math.cos(th), y + v * DT * math.sin(th)
        else:
            r = v / w
            nx = x + r * (math.sin(th + w * DT) - math.sin(th))
            ny = y - r * (math.cos(th + w * DT) - math.cos(th))
        inside = RADIUS < nx < self.width - RADIUS and RADIUS < ny < self.height - RADIUS
        d2 = (self.centres[:, 0] - nx) ** 2 + (self.centres[:, 1] - ny) ** 2
        collided = not inside or bool(np.any(d2 < (self.radii + RADIUS) ** 2))
        self.pose = self.start.copy() if collided else np.array([nx, ny, th + w * DT])
        return self.sense(), collided


def bounding_discs(obstacles: list[dict]) -> list[tuple[float, float, float]]:
    """Each obstacle's bounding disc: a circle as it is, any other shape by its vertices' centroid
    and farthest vertex."""
    from numpy_env import obstacle_polygons

    discs, polys = obstacle_polygons(obstacles)
    out = [tuple(map(float, d)) for d in discs]
    for p in polys:
        c = p.mean(axis=0)
        out.append((float(c[0]), float(c[1]), float(np.sqrt(((p - c) ** 2).sum(axis=1)).max())))
    return out


def scene_toml(m: rlnn.Map, discs: list[tuple[float, float, float]]) -> str:
    x, y, th = m.start
    lines = ['name = "paper-discs"', "[arena]", f"width = {m.width}", f"height = {m.height}", "[start]", f"x = {x}", f"y = {y}", f"theta = {th}"]
    for cx, cy, r in discs:
        lines += ["[[obstacles]]", 'shape = "circle"', f"center = [{cx}, {cy}]", f"radius = {r}"]
    return "\n".join(lines) + "\n"


def agreement(map_path: Path, env: LeanEnv, steps: int = 3000) -> tuple[float, int, int]:
    """Along a random walk of ``steps``: the largest reading difference from ``rlnn.Env`` at one
    ray per sensor on the same scene, the collisions, and the steps where the two disagree on one."""
    ours = rlnn.Env(str(map_path), config={"sensors": {"beam_rays": 1}}, seed=0)
    env.pose = env.start.copy()
    worst, collisions, disagree = float(np.abs(ours.observation - env.sense()).max()), 0, 0
    for a in np.random.default_rng(1).integers(0, 5, size=steps):
        obs, _, ours_collided, _ = ours.step(int(a))
        lean_obs, collided = env.step(int(a))
        collisions += collided
        disagree += bool(ours_collided) != collided
        worst = max(worst, float(np.abs(obs - lean_obs).max()))
    env.pose = env.start.copy()
    return worst, collisions, disagree


def lean_rate(env: LeanEnv, steps: int, actions: np.ndarray) -> float:
    env.sense()
    started = time.perf_counter()
    for a in actions[:steps]:
        env.step(int(a))
    return steps / (time.perf_counter() - started)


def rlnn_rate(binary: Path, map_path: Path, config_path: Path, steps: int) -> float:
    out = subprocess.run(
        [str(binary), "bench", "env", "--json", "--steps", str(steps), "--config", str(config_path), "--map", str(map_path)],
        check=True, capture_output=True, text=True,
    ).stdout
    return float(json.loads(out)["steps_per_s"])


@dataclass
class LeanResult:
    """One measurement of rlnn at one ray per sensor against the lean NumPy env."""

    ours: float
    lean: float
    repeats: int
    discs: int
    worst: float
    collisions: int
    disagree: int

    @property
    def ratio(self) -> float:
        return self.ours / self.lean


def measure(binary: Path, steps: int, repeats: int) -> LeanResult:
    """Both envs on the same scene, best of ``repeats``; rlnn takes 100x ``steps``."""
    m = rlnn.load_map("paper")
    discs = bounding_discs(m.obstacles)
    env = LeanEnv(np.array(discs), m.width, m.height, m.start)
    actions = np.random.default_rng(0).integers(0, 5, size=steps)
    with tempfile.TemporaryDirectory() as tmp:
        map_path, config_path = Path(tmp) / "paper-discs.toml", Path(tmp) / "one-ray.toml"
        map_path.write_text(scene_toml(m, discs))
        config_path.write_text("[env.sensors]\nbeam_rays = 1\n")
        worst, collisions, disagree = agreement(map_path, env)
        lean = max(lean_rate(env, steps, actions) for _ in range(repeats))
        ours = max(rlnn_rate(binary, map_path, config_path, 100 * steps) for _ in range(repeats))
    return LeanResult(ours, lean, repeats, len(discs), worst, collisions, disagree)


def section(r: LeanResult) -> str:
    """The `bench:lean` section of docs/BENCHMARKS.md, markers included."""
    when = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return (
        f"{BEGIN}\n## One ray per sensor, against the least NumPy env\n\n"
        f"`.venv/bin/python bench/lean_numpy_env.py --out docs/BENCHMARKS.md` (or `bench/run.py`), {when}, best of {r.repeats}: the `paper` map with "
        f"each of its {r.discs} obstacles replaced by its bounding disc, 8 single rays (`[env.sensors] beam_rays = 1`), "
        "uniformly random actions, one core.\n\n"
        "| system | env steps/s |\n|---|---|\n"
        f"| `rlnn bench env --config one-ray.toml --map paper-discs.toml` | {r.ours / 1e6:.2f} M |\n"
        f"| lean NumPy env (bench/lean_numpy_env.py: 8 analytic rays against discs and walls) | {r.lean / 1e3:.1f} k |\n\n"
        f"rlnn over the lean NumPy env: **{r.ratio:,.0f}x** (issue 14's goal: at least 100x). The two step the same "
        f"scene: along a 3,000-step random walk their readings differ by at most {r.worst:.1e} (f64 against f32) "
        f"and they disagree on {r.disagree} of its {r.collisions} collisions.\n{END}"
    )


def write(out: Path, text: str) -> None:
    """Put ``text`` in place of ``out``'s `bench:lean` section, or at its end."""
    doc = out.read_text()
    if BEGIN in doc:
        doc = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: text, doc, flags=re.S)
    else:
        doc = doc.rstrip("\n") + "\n\n" + text + "\n"
    out.write_text(doc)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=50_000, help="steps of the lean env (rlnn takes 100x as many)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats of each; the best is kept")
    ap.add_argument("--out", type=Path, default=None, help="a markdown file whose bench:lean section to rewrite")
    ap.add_argument("--rlnn", type=Path, default=ROOT / "target" / "release" / "rlnn", help="the rlnn binary to measure")
    a = ap.parse_args(argv)
    text = section(measure(a.rlnn, a.steps, a.repeats))
    print(text)
    if a.out is not None:
        write(a.out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
