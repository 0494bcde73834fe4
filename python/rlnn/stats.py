"""Interval statistics over seeds, as reproducibility reviewers ask for them (Henderson et al.,
"Deep reinforcement learning that matters", 2018; Agarwal et al., "Deep reinforcement learning at
the edge of the statistical precipice", 2021).

- :func:`iqm`: the interquartile mean, the mean of the middle half of the runs: robust to the odd
  outlying seed, and less noisy than the median.
- :func:`interval`: a point estimate with its 95% percentile-bootstrap confidence interval.
- :func:`probability_of_improvement`: the chance that a run of one learner beats a run of the
  other, with its interval.
- :func:`band`: a per-epoch interval of the mean, for the curves.

The resampling is ``scipy.stats.bootstrap``'s. Agarwal et al.'s stratified bootstrap (their
``rliable`` library) resamples runs within each task; with one map there is one task, and it is
the percentile bootstrap over seeds that scipy computes, so rliable would add its dependencies
(arch, seaborn, absl-py) and nothing else. Resampling is seeded: the same inputs give the same
intervals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Literal

import numpy as np
import numpy.typing as npt
from scipy import stats as _scipy

CONFIDENCE = 0.95
"""The confidence level of every interval."""
RESAMPLES = 10_000
"""Bootstrap resamples per interval (Agarwal et al. use 2,000 to 50,000)."""

Statistic = Literal["iqm", "mean", "median"]
Floats = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Interval:
    """A point estimate and its confidence interval."""

    estimate: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.estimate:.3f} [{self.low:.3f}, {self.high:.3f}]"

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies inside the interval (ends included)."""
        return self.low <= value <= self.high


def iqm(values: npt.ArrayLike, axis: int = 0) -> Floats:
    """The interquartile mean: the mean after cutting the lowest and highest 25% of ``values``."""
    return np.asarray(_scipy.trim_mean(np.asarray(values, dtype=np.float64), 0.25, axis=axis))


def _statistic(name: Statistic) -> Callable[..., Floats]:
    if name == "iqm":
        return iqm
    if name == "mean":
        return lambda x, axis=0: np.mean(x, axis=axis)
    if name == "median":
        return lambda x, axis=0: np.median(x, axis=axis)
    raise ValueError(f"statistic must be 'iqm', 'mean' or 'median', got {name!r}")


def _as_runs(values: npt.ArrayLike, what: str) -> Floats:
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"{what} needs one value per run and at least 2 runs, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{what} has a non-finite value")
    return x


def _bootstrap(
    samples: tuple[Floats, ...],
    f: Callable[..., Floats],
    estimate: float,
    confidence: float,
    resamples: int,
    seed: int,
) -> Interval:
    """``estimate`` with the percentile-bootstrap interval of ``f`` over ``samples``."""
    result = _scipy.bootstrap(
        samples,
        f,
        confidence_level=confidence,
        n_resamples=resamples,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    ci = result.confidence_interval
    return Interval(estimate, float(ci.low), float(ci.high))


def interval(
    values: npt.ArrayLike,
    statistic: Statistic = "iqm",
    *,
    confidence: float = CONFIDENCE,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> Interval:
    """``statistic`` of one value per run, with its percentile-bootstrap interval."""
    x = _as_runs(values, "interval")
    f = _statistic(statistic)
    estimate = float(f(x))
    if np.all(x == x[0]):
        # Every resample is the sample: scipy would warn about a degenerate distribution.
        return Interval(estimate, estimate, estimate)
    return _bootstrap((x,), f, estimate, confidence, resamples, seed)


def _improvement(x: Floats, y: Floats, axis: int = -1) -> Floats:
    """P(X > Y) + P(X = Y) / 2 over all pairs of runs (the Mann-Whitney U statistic / (n m))."""
    u = _scipy.mannwhitneyu(x, y, axis=axis, method="asymptotic").statistic
    return np.asarray(u / (x.shape[axis] * y.shape[axis]))


def probability_of_improvement(
    better: npt.ArrayLike,
    than: npt.ArrayLike,
    *,
    lower_is_better: bool = False,
    confidence: float = CONFIDENCE,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> Interval:
    """The probability that a run of ``better`` beats a run of ``than`` (ties count half), with a
    bootstrap interval that resamples each learner's runs apart (as rliable does)."""
    x = _as_runs(better, "probability_of_improvement")
    y = _as_runs(than, "probability_of_improvement")
    if lower_is_better:
        x, y = -x, -y
    estimate = float(_improvement(x, y))
    if np.all(x == x[0]) and np.all(y == y[0]):
        return Interval(estimate, estimate, estimate)
    return _bootstrap((x, y), _improvement, estimate, confidence, resamples, seed)


def band(
    curves: npt.ArrayLike,
    *,
    confidence: float = CONFIDENCE,
    resamples: int = 2_000,
    seed: int = 0,
) -> tuple[Floats, Floats, Floats]:
    """Mean over runs of ``curves`` (runs x epochs), and the per-epoch percentile-bootstrap
    interval of that mean: the band a learning curve is drawn with."""
    c = np.asarray(curves, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] < 2:
        raise ValueError(f"band needs a (runs, epochs) array of at least 2 runs, got shape {c.shape}")
    mean = c.mean(axis=0)
    flat = np.all(c == c[0], axis=0)
    low, high = mean.copy(), mean.copy()
    if not flat.all():
        result = _scipy.bootstrap(
            (c[:, ~flat],),
            lambda x, axis=0: np.mean(x, axis=axis),
            confidence_level=confidence,
            n_resamples=resamples,
            method="percentile",
            rng=np.random.default_rng(seed),
        )
        low[~flat] = result.confidence_interval.low
        high[~flat] = result.confidence_interval.high
    return mean, low, high
