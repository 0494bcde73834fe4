"""What one run's per-epoch collisions say: whether and when it learned, whether it ended clean,
whether it collapsed after learning. The paper's claims are judged by these, over many seeds.

Definitions (each over the epochs of one run, 1-based):

- *last-50 collisions*: the mean collisions per epoch over the last 50 epochs (fewer if the run
  is shorter).
- *clean*: no collision at all in those epochs: the paper's "without undergoing any collision".
- *learned by*: the first epoch from which the 10-epoch trailing mean of collisions stays below 1
  to the end of the run (``None`` if it never does).
- *collapsed*: after a 10-epoch window without a collision, a later 10-epoch window that averages
  one collision per epoch or more: the run had learned and then lost it.
- *spinning*: fewer than half of the last 50 epochs' steps are forward moves: the robot avoids
  collisions by turning in place (a disc that rotates never collides), not by wandering.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

WINDOW = 10
"""Epochs in the windows of *learned by* and *collapsed*."""
LAST = 50
"""Epochs at the end that *last-50* and *clean* look at."""


def trailing_mean(values: npt.ArrayLike, window: int = WINDOW) -> npt.NDArray[np.float64]:
    """Mean of each epoch's trailing ``window`` epochs (fewer at the start)."""
    x = np.asarray(values, dtype=np.float64)
    sums = np.cumsum(np.concatenate([[0.0], x]))
    ends = np.arange(1, len(x) + 1)
    starts = np.maximum(ends - window, 0)
    return np.asarray((sums[ends] - sums[starts]) / (ends - starts))


def learned_by(collisions: npt.ArrayLike, window: int = WINDOW) -> int | None:
    """First epoch from which the trailing ``window``-epoch mean of collisions stays below 1."""
    below = trailing_mean(collisions, window) < 1.0
    if not below[-1]:
        return None
    # The last epoch at or above 1, plus one: from there on every mean is below.
    above = np.flatnonzero(~below)
    return int(above[-1]) + 2 if above.size else 1


def collapsed(collisions: npt.ArrayLike, window: int = WINDOW) -> bool:
    """Whether a ``window``-epoch stretch without a collision is followed, at least a window
    later, by a ``window``-epoch stretch averaging one collision or more."""
    c = np.asarray(collisions, dtype=np.float64)
    if len(c) < 2 * window:
        return False
    means = trailing_mean(c, window)[window - 1 :]  # full windows only, by their last epoch
    clean = np.flatnonzero(means == 0.0)
    if clean.size == 0:
        return False
    later = means[clean[0] + window :]
    return bool((later >= 1.0).any())


@dataclass(frozen=True)
class RunOutcome:
    """The measures of one run (see the module docstring)."""

    last50_collisions: float
    last50_reward: float
    clean: bool
    learned_by: int | None
    collapsed: bool
    spinning: bool

    @staticmethod
    def of(collisions: npt.ArrayLike, reward: npt.ArrayLike, forward_share: npt.ArrayLike | None = None, last: int = LAST) -> RunOutcome:
        c = np.asarray(collisions, dtype=np.float64)
        r = np.asarray(reward, dtype=np.float64)
        n = min(last, len(c))
        tail = c[-n:]
        forward = 1.0 if forward_share is None else float(np.asarray(forward_share, dtype=np.float64)[-n:].mean())
        return RunOutcome(
            last50_collisions=float(tail.mean()),
            last50_reward=float(r[-n:].mean()),
            clean=bool((tail == 0).all()),
            learned_by=learned_by(c),
            collapsed=collapsed(c),
            spinning=forward < 0.5,
        )


def hull_area(x: npt.ArrayLike, y: npt.ArrayLike) -> float:
    """Area in square metres of the convex hull of a path (``scipy.spatial.ConvexHull``, qhull):
    a robot circling one obstacle sweeps a few square metres, one that wanders the room tens."""
    from scipy.spatial import ConvexHull, QhullError  # type: ignore[import-untyped]

    points = np.column_stack([np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)])
    if len(np.unique(points, axis=0)) < 3:
        return 0.0
    try:
        return float(ConvexHull(points).volume)  # in 2D, "volume" is the area
    except QhullError:  # every point on one line
        return 0.0
