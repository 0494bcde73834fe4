"""Goals in maps (issue 33): `Map.goals` reads `[[goals]]`, and a bad goal is a MapError."""

from __future__ import annotations

import pytest

import rlnn

ROOM = 'name = "room"\n[arena]\nwidth = 10.0\nheight = 6.0\n[start]\nx = 1.0\ny = 1.0\n'
WALL = '[[obstacles]]\nshape = "wall"\nfrom = [5.0, -0.5]\nto = [5.0, 6.5]\nthickness = 0.2\n'


def test_a_map_exposes_its_goals_in_file_order() -> None:
    # f32 coordinates, as every map's are.
    goals = rlnn.Map.builtin("goals").goals
    assert [tuple(pytest.approx(v, abs=1e-6) for v in g) for g in goals] == [
        (6.5, 1.2),
        (6.8, 4.8),
        (3.0, 4.5),
        (2.5, 1.5),
    ]
    assert rlnn.Map.builtin("paper").goals == []


def test_an_unreachable_goal_is_a_map_error_naming_it() -> None:
    text = ROOM + "[[goals]]\nx = 8.0\ny = 3.0\n" + WALL
    with pytest.raises(rlnn.MapError, match=r"goals\[0\]: \(8, 3\) cannot be reached from the start"):
        rlnn.Map.from_toml(text)


def test_a_goal_inside_an_obstacle_is_a_map_error_naming_both() -> None:
    text = ROOM + "[[goals]]\nx = 5.0\ny = 3.0\n" + WALL
    with pytest.raises(rlnn.MapError, match=r"goals\[0\].*overlaps obstacles\[0\] \(wall\)"):
        rlnn.Map.from_toml(text)
