"""Figures for the experiments, drawn with matplotlib's Agg backend (no window): the map to
scale, trajectories with collision marks (paper Figure 7), per-epoch curves with a bootstrap band
over seeds (Figure 8); and an animation of a trained robot, its frames and GIF made in Rust."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import matplotlib

matplotlib.use("Agg")

from matplotlib import patches  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from rlnn._rlnn import Map  # noqa: E402
from rlnn.experiments.measures import trailing_mean  # noqa: E402
from rlnn.envs import rendering  # noqa: E402

#: One colour per learner, the same in every figure.
COLOURS = {"rlnn": "#1f77b4", "tabular": "#d62728", "coarse": "#ff7f0e"}
#: Legend labels, in the paper's words.
LABELS = {"rlnn": "RLNN (network + replay)", "tabular": "normal RL (tabular Q-learning)"}
_DPI = 110


def draw_map(ax: Axes, map: Map, *, robot_radius: float = 0.25, sensor_range: float = 0.8) -> None:
    """The arena to scale (as the env's frames draw it), the start pose with the robot's
    footprint and the reach of its sensors (radius + range, dashed, as in the paper's Figure 5a),
    and axis labels in metres."""
    rendering.draw_map(ax, map, obstacle_colour="#8c8c8c")
    x, y, theta = map.start
    ax.add_patch(patches.Circle((x, y), robot_radius, facecolor="#2ca02c", edgecolor="black", alpha=0.8, zorder=4))
    ax.add_patch(patches.Circle((x, y), robot_radius + sensor_range, fill=False, linestyle="--", color="#2ca02c", linewidth=0.8, zorder=4))
    ax.annotate("", xy=(x + 0.45 * math.cos(theta), y + 0.45 * math.sin(theta)), xytext=(x, y), arrowprops=dict(arrowstyle="->", color="black"), zorder=5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_trajectory(ax: Axes, x: npt.ArrayLike, y: npt.ArrayLike, collision: npt.ArrayLike, *, colour: str, robot_radius: float = 0.25, footprints: int = 4, label: str | None = None) -> None:
    """A trajectory as a line, broken at each collision (the robot jumps back to its start), the
    collision points as dots, and the robot's footprint at a few evenly spaced points."""
    x, y, hit = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(collision, dtype=bool)
    # Split into segments at collisions: a collision row ends one segment.
    ends = np.flatnonzero(hit)
    start = 0
    first = True
    for end in [*ends, len(x) - 1]:
        seg = slice(start, end + 1)
        keep = ~hit[seg]
        if keep.sum() > 1 or (end in ends):
            xs = np.concatenate([x[seg][keep], x[end:end + 1]]) if end in ends else x[seg][keep]
            ys = np.concatenate([y[seg][keep], y[end:end + 1]]) if end in ends else y[seg][keep]
            ax.plot(xs, ys, color=colour, linewidth=1.2, label=label if first else None, zorder=3)
            first = False
        start = end + 1
    if hit.any():
        ax.plot(x[hit], y[hit], "o", color="black", markersize=4, zorder=6)
    free = np.flatnonzero(~hit)
    for i in free[np.linspace(0, len(free) - 1, footprints).astype(int)] if footprints and len(free) else []:
        ax.add_patch(patches.Circle((x[i], y[i]), robot_radius, fill=False, edgecolor=colour, linewidth=0.8, alpha=0.7, zorder=3))


def new_figure(width_in: float = 6.4, height_in: float = 4.0) -> Figure:
    """An Agg figure that needs no display."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=(width_in, height_in), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def moving_average(values: npt.ArrayLike, window: int) -> npt.NDArray[np.float64]:
    """Trailing moving average over ``window`` epochs (over fewer at the start); 1 is identity."""
    v = np.asarray(values, dtype=float)
    if window <= 1 or len(v) == 0:
        return v
    return trailing_mean(v, window)


def curve_figure(
    series: Mapping[str, npt.NDArray[Any]],
    *,
    ylabel: str,
    title: str,
    window: int = 1,
    steps_per_epoch: int = 1000,
    labels: Mapping[str, str] | None = None,
) -> Figure:
    """Per-epoch curves, one per learner: ``series[key]`` is a (seeds, epochs) array. Draws the
    mean over seeds (after a ``window``-epoch moving average) and its 95% percentile-bootstrap
    band over seeds (``rlnn.stats.band``; a single seed has no band)."""
    from rlnn import stats

    fig = new_figure()
    ax = fig.add_subplot()
    for key, values in series.items():
        values = np.asarray(values, dtype=float)
        smoothed = np.stack([moving_average(v, window) for v in values])
        epochs = np.arange(1, values.shape[1] + 1)
        colour = COLOURS.get(key, None)
        if len(smoothed) > 1:
            mean, low, high = stats.band(smoothed)
            ax.fill_between(epochs, low, high, color=colour, alpha=0.2, linewidth=0)
        else:
            mean = smoothed[0]
        name = (labels or {}).get(key, LABELS.get(key, key))
        ax.plot(epochs, mean, color=colour, linewidth=1.5, label=f"{name}, mean of {values.shape[0]} seeds")
    ax.set_xlabel(f"epoch ({steps_per_epoch} steps)")
    ax.set_ylabel(ylabel)
    band = "band: 95% bootstrap interval of the mean over seeds"
    suffix = f"{window}-epoch moving average; {band}" if window > 1 else band
    ax.set_title(f"{title}\n({suffix})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    return path


def greedy_gif(run: Any, map: str, path: Path, *, steps: int, width: int) -> Path:
    """The trained ``run`` (an ``rlnn.Run``) acting greedily on ``map`` from its start pose for
    ``steps`` steps (sensor noise seed 0), a frame every second step: its rays, its last 150
    positions, and the moving obstacles where they are."""
    import rlnn

    env_cfg = run.config["env"]
    env = rlnn.Env(map=map, config=env_cfg, seed=0)
    renderer = rendering.Renderer(env.map, env.robot_radius, env.sensor_angles_deg, env.sensor_reach, width=width)
    obs = env.reset(seed=0)
    trail: list[tuple[float, float]] = []
    frames = []
    for step in range(steps):
        obs, _, collided, _ = env.step(int(run.model.act(obs)))
        x, y, _ = env.pose
        trail = [] if collided else [*trail[-150:], (x, y)]
        if step % 2 == 0:
            renderer.draw(env.pose, env.sensor_distances(), trail, env.mover_positions() - env.mover_origins)
            frames.append(renderer.rgb())
    renderer.close()
    return animate(frames, path, fps=15)


def animate(frames: Sequence[npt.NDArray[np.uint8]], path: Path, fps: int = 20) -> Path:
    """Write RGB frames as a looping GIF (the core's encoder, :func:`rlnn.write_gif`)."""
    import rlnn

    path.parent.mkdir(parents=True, exist_ok=True)
    return Path(rlnn.write_gif(path, frames, fps))
