"""Lane groups from Python: a comparison trained in lane groups gives the bits of its runs
trained alone, and a bad lane count is refused before anything runs."""

from pathlib import Path

import pytest

import rlnn


def test_compare_in_lane_groups_equals_runs_alone(tmp_path: Path) -> None:
    tables = []
    for lanes in (1, 3):
        out = tmp_path / f"lanes{lanes}"
        runs = rlnn.compare(
            out=out,
            algos=["rlnn"],
            seeds=4,
            epochs=2,
            steps_per_epoch=300,
            checkpoint_every=0,
            lanes=lanes,
            progress=False,
        )
        assert len(runs) == 4
        tables.append((out / "compare.csv").read_bytes())
        models = [(out / f"rlnn-seed{k}" / "model.safetensors").read_bytes() for k in range(4)]
        if lanes == 1:
            alone = models
        else:
            assert models == alone
    assert tables[0] == tables[1]


@pytest.mark.parametrize("lanes", [0, -1, 2.5, True])
def test_compare_refuses_a_bad_lane_count(tmp_path: Path, lanes: object) -> None:
    with pytest.raises(rlnn.ArgumentError, match="lanes"):
        rlnn.compare(out=tmp_path / "out", algos=["rlnn"], seeds=2, epochs=1, lanes=lanes)  # type: ignore[arg-type]
    assert not (tmp_path / "out").exists()
