"""Occupancy-grid maps from Python: a map_server YAML and image load as a map the env drives in,
and a bad one raises MapError naming its file."""

from pathlib import Path

import pytest

import rlnn

YAML = "image: room.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


def write_room(folder: Path, yaml: str = YAML) -> Path:
    """A 3 x 2 m room of 0.1 m cells, walls one cell thick, and its map file."""
    w, h = 30, 20
    cells = bytes(0 if r in (0, h - 1) or c in (0, w - 1) else 254 for r in range(h) for c in range(w))
    (folder / "room.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + cells)
    (folder / "room.yaml").write_text(yaml)
    path = folder / "room.toml"
    path.write_text('name = "room"\n[grid]\nyaml = "room.yaml"\n[start]\nx = 1.5\ny = 1.0\ntheta = 0.0\n')
    return path


def test_a_grid_map_loads_and_the_robot_drives_into_its_walls(tmp_path: Path) -> None:
    m = rlnn.load_map(write_room(tmp_path))
    assert (m.width, m.height) == (pytest.approx(3.0), pytest.approx(2.0))
    assert {o["shape"] for o in m.obstacles} == {"box"}
    # The wall boxes cover the grid's blocked cells (its one-cell border) and no free cell:
    # each cell's centre is inside a box exactly when the cell is blocked, and the boxes'
    # area is the blocked cells' area (no box overlaps another).
    w, h, cell = 30, 20, 0.1
    boxes = [(o["center"], o["half_extents"]) for o in m.obstacles]

    def covered(x: float, y: float) -> int:
        return sum(abs(x - c[0]) < e[0] and abs(y - c[1]) < e[1] for c, e in boxes)

    blocked = 0
    for row in range(h):
        for col in range(w):
            wall = row in (0, h - 1) or col in (0, w - 1)
            blocked += wall
            # Image row 0 is the top of the map.
            x, y = (col + 0.5) * cell, (h - row - 0.5) * cell
            assert covered(x, y) == int(wall), (row, col)
    assert sum(4 * e[0] * e[1] for _, e in boxes) == pytest.approx(blocked * cell * cell)
    # Driving ahead from (1.5, 1.0) facing +x, the body (radius 0.25) meets the grid's right
    # wall, whose inner face is at x = 2.9, not the arena's edge at 3.0.
    env = rlnn.Env(map=m)
    hits = []
    for _ in range(100):
        *_, info = env.step(0)
        if info["collision_pose"] is not None:
            hits.append(info["collision_pose"])
    assert hits
    assert 2.9 - 0.25 - 0.06 <= hits[0][0] <= 2.9 - 0.25 + 1e-3, hits[0]


@pytest.mark.parametrize(
    ("change", "needle"),
    [(("0.1", "0"), "resolution"), (("0.65", "2.0"), "occupied_thresh"), (("room.pgm", "gone.pgm"), "gone.pgm")],
)
def test_a_bad_grid_raises_map_error_naming_its_file(tmp_path: Path, change: tuple[str, str], needle: str) -> None:
    path = write_room(tmp_path, YAML.replace(*change))
    with pytest.raises(rlnn.MapError, match=needle):
        rlnn.load_map(path)
