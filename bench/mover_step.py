"""Env step cost against the number of moving obstacles (issue 15), each world beside itself frozen.

A world of N movers is a square room with N discs of 0.15 m on a 2 m lattice, a third each on
waypoint routes (a 1 m pingpong), bouncing and walking at random, all at 0.3 m/s; its frozen twin
is the same map with every motion table removed. Both are stepped with random actions by
`rlnn bench env --map` (one core), the built-in `warehouse` and its frozen twin too.

    .venv/bin/python bench/mover_step.py [--movers 0 10 100 1000] [--steps 300000]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import tempfile
from pathlib import Path

SPACING = 2.0
RADIUS = 0.15
SPEED = 0.3


def lattice_map(movers: int, moving: bool) -> str:
    """The room of `movers` discs; their motions only if `moving`."""
    side = max(8.0, SPACING * (math.ceil(math.sqrt(max(movers, 1))) + 1))
    lines = [f'name = "movers{movers}"', "[arena]", f"width = {side}", f"height = {side}", "[start]", "x = 1.0", "y = 1.0"]
    per_row = max(1, int((side - SPACING) / SPACING))
    for k in range(movers):
        x, y = SPACING * (1 + k % per_row) + 0.5, SPACING * (1 + k // per_row) + 0.5
        lines += ["[[obstacles]]", 'shape = "circle"', f"center = [{x}, {y}]", f"radius = {RADIUS}"]
        if not moving:
            continue
        lines.append("[obstacles.motion]")
        match k % 3:
            case 0:
                lines += ['kind = "waypoints"', f"points = [[{x}, {y}], [{x + 1.0}, {y}]]", f"speed = {SPEED}", 'mode = "pingpong"']
            case 1:
                lines += ['kind = "bounce"', f"velocity = [{SPEED * 0.6}, {SPEED * 0.8}]"]
            case _:
                lines += ['kind = "random_walk"', f"speed = {SPEED}", "turn_sd_deg = 60.0"]
    return "\n".join(lines) + "\n"


def frozen_text(path: Path) -> str:
    """A map file's text with its motion tables removed."""
    out, skipping = [], False
    for line in path.read_text().splitlines():
        if line.strip() == "[obstacles.motion]":
            skipping = True
            continue
        if skipping and (line.startswith("[") or not line.strip()):
            skipping = False
        if not skipping:
            out.append(line)
    return "\n".join(out) + "\n"


def bench(rlnn: str, map_arg: str, steps: int) -> float:
    out = subprocess.run([rlnn, "bench", "env", "--map", map_arg, "--steps", str(steps), "--json"], check=True, capture_output=True, text=True)
    return float(json.loads(out.stdout)["steps_per_s"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movers", type=int, nargs="+", default=[0, 10, 100, 1000])
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--rlnn", default="target/release/rlnn")
    args = parser.parse_args()
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        worlds: list[tuple[str, Path, Path]] = []
        for n in args.movers:
            moving, still = folder / f"movers{n}.toml", folder / f"frozen{n}.toml"
            moving.write_text(lattice_map(n, True))
            still.write_text(lattice_map(n, False))
            worlds.append((f"lattice, {n} movers", moving, still))
        still = folder / "warehouse-frozen.toml"
        still.write_text(frozen_text(root / "maps" / "warehouse.toml"))
        worlds.append(("`warehouse` (6 movers, 5 static)", root / "maps" / "warehouse.toml", still))
        print("| world | moving: steps/s | µs/step | frozen: steps/s | µs/step | moving / frozen |")
        print("|---|---|---|---|---|---|")
        for name, moving, still in worlds:
            a, b = bench(args.rlnn, str(moving), args.steps), bench(args.rlnn, str(still), args.steps)
            print(f"| {name} | {a:,.0f} | {1e6 / a:.2f} | {b:,.0f} | {1e6 / b:.2f} | {a / b:.2f} |")


if __name__ == "__main__":
    main()
