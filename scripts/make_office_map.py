"""Write maps/office.pgm and maps/office.yaml: the occupancy grid of the built-in office map
(issue 15), a 12 m x 8 m floor at 5 cm cells, drawn here so that it can be changed and redrawn.

    python scripts/make_office_map.py

A corridor 1.5 m wide runs across the middle; three rooms open off it below and two above
through 1 m doors, with desks in them. A 2 m x 2 m corner the survey never reached is unknown
(grey), which rlnn reads as wall. Values follow ROS map_server: 254 free, 0 occupied, 205 unknown.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

RESOLUTION = 0.05  # metres per cell
WIDTH, HEIGHT = 12.0, 8.0
FREE, WALL, UNKNOWN = 254, 0, 205


def main() -> None:
    cols, rows = round(WIDTH / RESOLUTION), round(HEIGHT / RESOLUTION)
    grid = np.full((rows, cols), FREE, dtype=np.uint8)

    def fill(x0: float, y0: float, x1: float, y1: float, value: int = WALL) -> None:
        """The cells of [x0, x1] x [y0, y1] (metres, y up; image row 0 is the top)."""
        c0, c1 = round(x0 / RESOLUTION), round(x1 / RESOLUTION)
        r0, r1 = rows - round(y1 / RESOLUTION), rows - round(y0 / RESOLUTION)
        grid[max(r0, 0) : min(r1, rows), max(c0, 0) : min(c1, cols)] = value

    t = 0.15  # outer walls
    fill(0, 0, WIDTH, t), fill(0, HEIGHT - t, WIDTH, HEIGHT), fill(0, 0, t, HEIGHT), fill(WIDTH - t, 0, WIDTH, HEIGHT)
    low, high, w = 3.25, 4.75, 0.1  # the corridor's free band and the inner wall thickness
    for y0 in (low - w, high):
        fill(0, y0, WIDTH, y0 + w)
    for x in (4.0, 8.0):  # rooms below
        fill(x - w / 2, 0, x + w / 2, low)
    fill(6.0 - w / 2, high, 6.0 + w / 2, HEIGHT)  # rooms above
    for x in (2.0, 6.0, 10.0):  # doors below
        fill(x - 0.5, low - w, x + 0.5, low, FREE)
    for x in (3.0, 9.0):  # doors above
        fill(x - 0.5, high, x + 0.5, high + w, FREE)
    for desk in ((1.0, 1.0, 2.2, 1.6), (5.0, 1.2, 6.5, 2.0), (9.5, 0.8, 10.7, 1.4), (2.0, 6.2, 3.5, 6.8), (7.5, 5.8, 9.0, 6.4)):
        fill(*desk)
    fill(WIDTH - 2.0, HEIGHT - 2.0, WIDTH, HEIGHT, UNKNOWN)

    maps = Path(__file__).resolve().parent.parent / "maps"
    header = f"P5\n# rlnn office map: scripts/make_office_map.py\n{cols} {rows}\n255\n".encode()
    (maps / "office.pgm").write_bytes(header + grid.tobytes())
    (maps / "office.yaml").write_text(
        "image: office.pgm\n"
        f"resolution: {RESOLUTION}\n"
        "origin: [0.0, 0.0, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
    )


if __name__ == "__main__":
    main()
