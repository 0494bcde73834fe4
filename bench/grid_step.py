"""Env step cost against the size of an occupancy-grid map (issue 15), beside the `paper` map.

Each grid is an office floor at 5 cm a cell: square rooms 4 m across, walls 10 cm thick, a
doorway 1 m wide in every wall, drawn into a PGM with its map_server YAML. Each is stepped with
random actions by `rlnn bench env --map` (one core), as the `paper` map is in the same run.

    .venv/bin/python bench/grid_step.py [--sizes 100 1000 4000] [--steps 500000]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

RESOLUTION = 0.05
ROOM = 80  # cells: 4 m
WALL = 2  # cells: 10 cm
DOOR = 20  # cells: 1 m


def office(cells: int) -> np.ndarray:
    """A `cells` x `cells` grey image (254 free, 0 wall) of rooms with doorways."""
    grid = np.full((cells, cells), 254, dtype=np.uint8)
    grid[:WALL, :] = grid[-WALL:, :] = grid[:, :WALL] = grid[:, -WALL:] = 0
    for k in range(ROOM, cells - WALL, ROOM):
        grid[k : k + WALL, :] = 0
        grid[:, k : k + WALL] = 0
        # A doorway in every wall segment between two crossings.
        for m in range(0, cells, ROOM):
            door = slice(m + (ROOM - DOOR) // 2, m + (ROOM + DOOR) // 2)
            grid[k : k + WALL, door] = 254
            grid[door, k : k + WALL] = 254
    return grid


def write_map(folder: Path, cells: int) -> Path:
    image = office(cells)
    header = f"P5\n{cells} {cells}\n255\n".encode()
    (folder / f"office{cells}.pgm").write_bytes(header + image.tobytes())
    (folder / f"office{cells}.yaml").write_text(
        f"image: office{cells}.pgm\nresolution: {RESOLUTION}\norigin: [0.0, 0.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    room = min(ROOM, cells) * RESOLUTION / 2
    path = folder / f"office{cells}.toml"
    path.write_text(
        f'name = "office{cells}"\n[grid]\nyaml = "office{cells}.yaml"\n'
        f"[start]\nx = {room}\ny = {room}\ntheta = 0.0\n"
    )
    return path


def bench(rlnn: str, map_arg: str, steps: int) -> dict:
    out = subprocess.run(
        [rlnn, "bench", "env", "--map", map_arg, "--steps", str(steps), "--json"],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 4000])
    parser.add_argument("--steps", type=int, default=500_000)
    parser.add_argument("--rlnn", default="target/release/rlnn")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        paper = bench(args.rlnn, "paper", args.steps)
        print("| map | cells | wall boxes | env steps/s | x `paper` |")
        print("|---|---|---|---|---|")
        print(f"| `paper` | - | - | {paper['steps_per_s']:,.0f} | 1.00 |")
        for cells in args.sizes:
            path = write_map(folder, cells)
            check = subprocess.run([args.rlnn, "map", "check", str(path)], check=True, capture_output=True, text=True)
            boxes = next(line for line in check.stdout.splitlines() if line.startswith("grid")).split()[-3]
            result = bench(args.rlnn, str(path), args.steps)
            ratio = result["steps_per_s"] / paper["steps_per_s"]
            print(f"| office, {cells * RESOLUTION:g} m square | {cells} x {cells} | {boxes} | {result['steps_per_s']:,.0f} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
