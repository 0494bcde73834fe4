"""What CPython's stable ABI costs a step: the abi3 wheel against a per-version build of the same
source, both built with `maturin build --release`, each installed in its own venv.

The per-version wheel comes from a temporary git worktree of HEAD whose Cargo.toml drops pyo3's
`abi3-py310` feature (sharing this checkout's target folder, so only pyo3 and the two rlnn
crates rebuild). The two venvs then run the same measurement in alternating rounds, so that a
drift of the machine touches both alike: `rlnn.Env.step` one call at a time, and `rlnn.VecEnv.step`
of 1 and 64 worlds, uniformly random actions on the `paper` map.

    .venv/bin/python bench/abi3.py [--rounds 7] [--steps 100000] [--work /tmp/rlnn-abi3]
    .venv/bin/python bench/abi3.py --abi3-wheel A.whl --per-version-wheel B.whl   # prebuilt

Prints a markdown table: the median rate of each build over the rounds, its range, and the\nratio of the two within each round (median and range).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ABI3_LINE = 'pyo3 = { version = "0.30", features = ["abi3-py310"] }'

#: Run inside each venv: env steps/s of each case, best of 3 passes (as bench/measure.py does).
CHILD = """
import json, sys, time
import numpy as np
import rlnn
steps = int(sys.argv[1])
rng = np.random.default_rng(0)
def best(step, n, per_call=1):
    step(0)
    rates = []
    for _ in range(3):
        t = time.perf_counter()
        for i in range(n):
            step(i)
        rates.append(n * per_call / (time.perf_counter() - t))
    return max(rates)
env = rlnn.Env("paper", seed=0)
acts = rng.integers(0, 5, size=steps + 1).tolist()
out = {"Env.step": best(lambda i: env.step(acts[i]), steps)}
for worlds in (1, 64):
    v = rlnn.VecEnv(worlds, "paper", seed=0)
    calls = max(steps // worlds, 200)
    va = rng.integers(0, 5, size=(calls + 1, worlds), dtype=np.int64)
    out[f"VecEnv.step ({worlds} worlds)"] = best(lambda i: v.step(va[i]), calls, worlds)
print(json.dumps(out))
"""


def run(cmd: list[str], **kw: object) -> None:
    print("$", " ".join(cmd), file=sys.stderr)
    subprocess.run(cmd, check=True, **kw)  # type: ignore[call-overload]


def build(source: Path, out: Path) -> Path:
    maturin = Path(sys.executable).with_name("maturin")
    env = {**os.environ, "CARGO_TARGET_DIR": str(ROOT / "target"), "VIRTUAL_ENV": str(Path(sys.executable).parents[1])}
    run([str(maturin), "build", "--release", "--out", str(out), "--interpreter", sys.executable], cwd=source, env=env)
    (wheel,) = sorted(out.glob("rlnn-*.whl"))
    return wheel


def build_wheels(work: Path) -> tuple[Path, Path]:
    abi3 = build(ROOT, work / "wheels-abi3")
    tree = work / "per-version-src"
    if not tree.exists():
        run(["git", "worktree", "add", "--detach", str(tree), "HEAD"], cwd=ROOT)
    manifest = tree / "Cargo.toml"
    text = manifest.read_text()
    if ABI3_LINE not in text:
        sys.exit(f"bench/abi3.py: {ABI3_LINE!r} is not in Cargo.toml any more; update ABI3_LINE")
    manifest.write_text(text.replace(ABI3_LINE, 'pyo3 = "0.30"'))
    per_version = build(tree, work / "wheels-per-version")
    run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT)
    return abi3, per_version


def venv_with(wheel: Path, where: Path) -> Path:
    python = where / "bin" / "python"
    if not python.exists():
        run([sys.executable, "-m", "venv", str(where)])
    run([str(python), "-m", "pip", "install", "--quiet", "--force-reinstall", "--no-deps", str(wheel)])
    run([str(python), "-m", "pip", "install", "--quiet", "numpy", "gymnasium>=1.0", "matplotlib", "scipy"])
    return python


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--work", type=Path, default=Path("/tmp/rlnn-abi3"))
    ap.add_argument("--abi3-wheel", type=Path)
    ap.add_argument("--per-version-wheel", type=Path)
    a = ap.parse_args()
    a.work.mkdir(parents=True, exist_ok=True)
    if a.abi3_wheel and a.per_version_wheel:
        wheels = {"abi3": a.abi3_wheel, "per-version": a.per_version_wheel}
    else:
        abi3, per_version = build_wheels(a.work)
        wheels = {"abi3": abi3, "per-version": per_version}
    pythons = {k: venv_with(w, a.work / f"venv-{k}") for k, w in wheels.items()}

    rates: dict[str, dict[str, list[float]]] = {k: {} for k in pythons}
    for r in range(a.rounds):
        order = list(pythons) if r % 2 == 0 else list(reversed(pythons))
        for build_name in order:
            p = subprocess.run(
                [str(pythons[build_name]), "-c", CHILD, str(a.steps)], cwd=a.work, capture_output=True, text=True, check=True
            )
            for case, rate in json.loads(p.stdout).items():
                rates[build_name].setdefault(case, []).append(rate)
        print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)

    print(f"Wheels: {', '.join(w.name for w in wheels.values())}; {a.rounds} alternating rounds, best of 3 passes each.\n")
    # The ratio is taken within each round (the two builds ran back to back there), so a load
    # that comes and goes between rounds cancels out of it.
    print("| case | per-version build, steps/s (range) | abi3, steps/s (range) | abi3 / per-version, per round: median (range) |")
    print("|---|---:|---:|---:|")
    for case in rates["abi3"]:
        pv, ab = rates["per-version"][case], rates["abi3"][case]
        ratios = [x / y for x, y in zip(ab, pv)]
        print(
            f"| `{case}` | {statistics.median(pv):,.0f} ({min(pv):,.0f}-{max(pv):,.0f}) "
            f"| {statistics.median(ab):,.0f} ({min(ab):,.0f}-{max(ab):,.0f}) "
            f"| {statistics.median(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f}) |"
        )


if __name__ == "__main__":
    main()
