"""The Gymnasium observation space of an rlnn world, from its observation layout."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces


def observation_box(core: Any) -> spaces.Box[np.float32]:
    """A float32 ``Box`` with one entry per ``core.observation_layout`` entry, each within its
    ``low`` and ``high`` (readings in [0, 1], their deltas in [-1, 1], a last continuous action's
    numbers in [-1, 1])."""
    layout = core.observation_layout
    low = np.array([e["low"] for e in layout], dtype=np.float32)
    high = np.array([e["high"] for e in layout], dtype=np.float32)
    return spaces.Box(low, high, (len(layout),), np.float32)
