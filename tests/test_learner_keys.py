"""The learner and reward keys added against the late collapse and for the reward reading:
bad values raise a ValueError naming the key; good ones train."""

from __future__ import annotations

import pytest

import rlnn


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ({"rlnn": {"collision_memory": 100, "collision_share": 1.5}}, "rlnn.collision_share"),
        ({"rlnn": {"collision_memory": 0, "collision_share": 0.5}}, "rlnn.collision_share"),
        ({"rlnn": {"huber_delta": 0.0}}, "rlnn.huber_delta"),
        ({"rlnn": {"double_q": True, "target_sync_every": 0}}, "rlnn.double_q"),
        ({"env": {"reward": {"left_rotation": float("nan")}}}, "env.reward.left_rotation"),
    ],
)
def test_bad_values_name_their_key(config: dict, key: str) -> None:
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        rlnn.train(config, epochs=1, steps_per_epoch=10)


def test_the_new_keys_train_and_come_back_resolved() -> None:
    config = {
        "rlnn": {"collision_memory": 50, "collision_share": 0.0625, "double_q": True, "loss": "huber"},
        "env": {"reward": {"right_forward": 0.0, "left_forward": 0.0}},
    }
    run = rlnn.train(config, epochs=2, steps_per_epoch=60, seed=1)
    assert run.config["rlnn"]["collision_memory"] == 50
    assert run.config["env"]["reward"]["right_forward"] == 0.0
    again = rlnn.train(config, epochs=2, steps_per_epoch=60, seed=1)
    assert (run.metrics["reward"] == again.metrics["reward"]).all()
