"""ROS map_server maps as they come (issue 32): a YAML beside its image loads, trains and drives
in the Gymnasium envs with no TOML written; ``start=`` places the robot; bad starts raise typed
errors naming what is wrong."""

from pathlib import Path

import gymnasium as gym
import pytest

import rlnn
import rlnn.envs  # noqa: F401  (registers the envs)

YAML = "image: room.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


def write_room(folder: Path) -> Path:
    """A 3 x 2 m room of 0.1 m cells with walls one cell thick: its YAML, beside its image."""
    w, h = 30, 20
    cells = bytes(0 if r in (0, h - 1) or c in (0, w - 1) else 254 for r in range(h) for c in range(w))
    (folder / "room.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + cells)
    path = folder / "room.yaml"
    path.write_text(YAML)
    return path


def test_load_map_reads_a_yaml_named_for_its_file_starting_at_its_most_open_cell(tmp_path: Path) -> None:
    m = rlnn.load_map(write_room(tmp_path))
    assert m.name == "room"
    assert (m.width, m.height) == (pytest.approx(3.0), pytest.approx(2.0))
    # Rows 9 and 10 tie for the most open; of the middle cells nearest the centre, the top row's
    # first: column 14, row 9 from the top.
    assert m.start == (pytest.approx(1.45), pytest.approx(1.05), 0.0)


def test_start_places_the_robot_on_any_map_and_is_checked(tmp_path: Path) -> None:
    yaml = write_room(tmp_path)
    assert rlnn.load_map(yaml, start=(1.0, 0.8, 0.5)).start == (1.0, pytest.approx(0.8), 0.5)
    assert rlnn.load_map("paper", start=(1.2, 1.3)).start == (pytest.approx(1.2), pytest.approx(1.3), 0.0)
    assert rlnn.load_map(rlnn.load_map(yaml), start=(2.0, 1.0)).start[:2] == (2.0, 1.0)
    with pytest.raises(rlnn.MapError, match="outside the grid"):
        rlnn.load_map(yaml, start=(5.0, 1.0))
    with pytest.raises(rlnn.MapError, match="wall cell"):
        rlnn.load_map(yaml, start=(0.05, 1.0))
    with pytest.raises(rlnn.MapError, match=r"\[\[starts\]\]"):
        rlnn.load_map("swarm", start=(1.0, 1.0))
    for bad in ["1,2", (1.0,), (1, 2, 3, 4), {"x": 1}]:
        with pytest.raises(rlnn.ArgumentError, match="start must be"):
            rlnn.load_map(yaml, start=bad)


def test_the_gymnasium_envs_drive_on_a_yaml_from_the_given_start(tmp_path: Path) -> None:
    yaml = write_room(tmp_path)
    env = gym.make("rlnn/ObstacleAvoidance-v0", map=str(yaml), start=(1.0, 1.0, 0.0))
    _, info = env.reset(seed=0)
    assert list(info["pose"][:2]) == [pytest.approx(1.0), pytest.approx(1.0)]
    env.step(0)
    env.close()
    vec = rlnn.envs.ObstacleAvoidanceVectorEnv(2, map=yaml)
    vec.reset(seed=0)
    assert vec.core.map.start[:2] == (pytest.approx(1.45), pytest.approx(1.05))
    vec.close()


def test_train_runs_on_a_yaml_and_keeps_the_given_start(tmp_path: Path) -> None:
    yaml = write_room(tmp_path)
    run = rlnn.train(map=str(yaml), start=(1.0, 1.0, 0.0), epochs=1, steps_per_epoch=20, progress=False)
    assert run.config["start"] == {"x": 1.0, "y": 1.0, "theta": 0.0}
    assert list(run.metrics["epoch"]) == [1]
    with pytest.raises(rlnn.MapError, match="wall cell"):
        rlnn.train(map=str(yaml), start=(0.05, 1.0), epochs=1, steps_per_epoch=20, progress=False)
