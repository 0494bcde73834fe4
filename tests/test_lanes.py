"""Lane groups from Python: a comparison or a sweep trained in lane groups gives the bits of its
runs trained alone, and a bad lane count is refused before anything runs."""

from pathlib import Path
from typing import Any

import pytest

import rlnn
from rlnn import _rlnn


def test_compare_in_lane_groups_equals_runs_alone(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    reports: list[dict[str, Any]] = []
    native = _rlnn.compare

    def keep_report(*args: Any, **kwargs: Any) -> dict[str, Any]:
        reports.append(native(*args, **kwargs))
        return reports[-1]

    monkeypatch.setattr(_rlnn, "compare", keep_report)
    outputs = []
    for lanes in (1, 4):
        out = tmp_path / f"lanes{lanes}"
        runs = rlnn.compare(
            out=out, algos=["rlnn"], seeds=4, epochs=2, steps_per_epoch=300, checkpoint_every=0, lanes=lanes, workers=1, progress=False
        )
        assert len(runs) == 4
        models = [(out / f"rlnn-seed{k}" / "model.safetensors").read_bytes() for k in range(4)]
        outputs.append(((out / "compare.csv").read_bytes(), models))
    assert [r["in_lanes"] for r in reports] == [0, 4]
    assert outputs[0] == outputs[1]


def test_sweep_in_lane_groups_equals_trials_alone(tmp_path: Path) -> None:
    spec = {"seeds": 3, "algos": ["rlnn"], "base": {"epochs": 2, "steps_per_epoch": 300, "checkpoint_every": 0}}
    alone = rlnn.sweep(spec, tmp_path / "alone", lanes=1, workers=1, plot=False, progress=False)
    grouped = rlnn.sweep(spec, tmp_path / "grouped", lanes=3, workers=1, plot=False, progress=False)
    assert (alone.in_lanes, grouped.in_lanes) == (0, 3)
    assert alone.rows() == grouped.rows()


@pytest.mark.parametrize("lanes", [0, -1, 2.5, True])
def test_compare_refuses_a_bad_lane_count(tmp_path: Path, lanes: object) -> None:
    with pytest.raises(rlnn.ArgumentError, match="lanes"):
        rlnn.compare(out=tmp_path / "out", algos=["rlnn"], seeds=2, epochs=1, lanes=lanes)  # type: ignore[arg-type]
    assert not (tmp_path / "out").exists()
