"""Interval statistics (rlnn.stats) on cases whose answers are known, and the run measures
(rlnn.experiments.measures) on hand-made collision curves."""

from __future__ import annotations

import numpy as np
import pytest

from rlnn import stats
from rlnn.experiments.measures import RunOutcome, collapsed, hull_area, learned_by, trailing_mean


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    # 8 runs: the lowest two and the highest two are cut, the middle four averaged.
    assert stats.iqm([100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -50.0]) == pytest.approx(3.5)
    assert stats.iqm([0.0, 0.0, 0.0, 9.0]) == pytest.approx(0.0)


def test_an_interval_of_identical_runs_is_the_point_itself() -> None:
    i = stats.interval([0.0] * 20, "mean")
    assert (i.estimate, i.low, i.high) == (0.0, 0.0, 0.0)


def test_intervals_are_seeded_and_contain_their_estimate() -> None:
    x = np.random.default_rng(3).exponential(size=20)
    a, b = stats.interval(x, "iqm", seed=1), stats.interval(x, "iqm", seed=1)
    assert a == b
    assert a.low < a.estimate < a.high
    assert stats.interval(x, "mean").estimate == pytest.approx(x.mean())


def test_the_iqm_interval_covers_the_true_iqm_at_about_its_nominal_rate() -> None:
    # Normal runs: the population IQM is the mean, 0. Over 150 experiments of 20 runs each a
    # 95% interval should miss about 7 times; percentile intervals of a trimmed mean run a
    # little narrow at n = 20, so accept 82% to 99% coverage.
    rng = np.random.default_rng(7)
    hits = sum(stats.interval(rng.normal(size=20), "iqm", resamples=1_000, seed=k).contains(0.0) for k in range(150))
    assert 123 <= hits <= 148, hits


def test_probability_of_improvement_counts_pairs_and_ties_half() -> None:
    # x beats y in 3 of 4 pairs, ties in 1: (3 + 0.5) / 4.
    p = stats.probability_of_improvement([2.0, 1.0], [1.0, 0.0])
    assert p.estimate == pytest.approx(0.875)
    # Lower is better: fewer collisions beat more.
    fewer = stats.probability_of_improvement([0.0, 0.0, 0.0], [1.0, 2.0, 0.0], lower_is_better=True)
    assert fewer.estimate == pytest.approx((6 + 1.5) / 9)
    assert fewer.low <= fewer.estimate <= fewer.high
    same = stats.probability_of_improvement([0.0, 0.0], [0.0, 0.0])
    assert (same.estimate, same.low, same.high) == (0.5, 0.5, 0.5)


def test_bands_bound_the_mean_and_collapse_where_runs_agree() -> None:
    curves = np.array([[0.0, 1.0, 5.0], [0.0, 3.0, 6.0], [0.0, 2.0, 9.0]])
    mean, low, high = stats.band(curves)
    assert mean.tolist() == pytest.approx([0.0, 2.0, 20 / 3])
    assert low[0] == high[0] == 0.0
    assert (low <= mean).all() and (mean <= high).all()


def test_bad_input_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="at least 2 runs"):
        stats.interval([1.0])
    with pytest.raises(ValueError, match="non-finite"):
        stats.interval([1.0, float("nan")])
    with pytest.raises(ValueError, match="statistic"):
        stats.interval([1.0, 2.0], "mode")  # type: ignore[arg-type]


def test_learned_by_is_where_the_trailing_mean_stays_below_one() -> None:
    c = [5, 5, 5] + [0] * 17
    # Trailing 10-epoch means: 15 / k up to epoch 10, 10 / 10 at epoch 11 (epochs 2 to 11),
    # 5 / 10 from epoch 12.
    assert trailing_mean(c)[10:12].tolist() == [1.0, 0.5]
    assert learned_by(c) == 12
    assert learned_by([3] * 30) is None
    assert learned_by([0] * 30) == 1


def test_a_collapse_is_a_bad_window_after_a_clean_one() -> None:
    learned_then_lost = [3] * 10 + [0] * 20 + [2] * 10
    assert collapsed(learned_then_lost)
    never_clean = [1, 0] * 30
    assert not collapsed(never_clean)
    clean_then_rare = [3] * 10 + [0] * 20 + [1] + [0] * 19
    assert not collapsed(clean_then_rare)


def test_run_outcomes_of_a_clean_and_a_collapsed_run() -> None:
    clean = RunOutcome.of([2] * 10 + [0] * 90, [20.0] * 100)
    assert clean.clean and not clean.collapsed and clean.last50_collisions == 0.0
    lost = RunOutcome.of([2] * 10 + [0] * 60 + [3] * 30, [20.0] * 100)
    assert not lost.clean and lost.collapsed and lost.last50_collisions == pytest.approx(1.8)
    assert lost.learned_by is None


def test_the_hull_of_a_circle_and_of_a_line() -> None:
    t = np.linspace(0.0, 2 * np.pi, 400)
    assert hull_area(np.cos(t), np.sin(t)) == pytest.approx(np.pi, rel=1e-3)
    assert hull_area([0.0, 1.0, 2.0], [0.0, 1.0, 2.0]) == 0.0
    assert hull_area([1.0] * 5, [2.0] * 5) == 0.0
