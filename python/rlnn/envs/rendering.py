"""Drawing a world with matplotlib: the arena and its obstacles, the robot, its sensor rays and
its trail. ``rgb_array`` frames come from an Agg canvas (no window); ``human`` uses pyplot."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from rlnn._rlnn import Map

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: Frame width in pixels (the height follows the arena's aspect ratio).
FRAME_WIDTH = 480
_DPI = 100
#: Ray colours (RGBA): red where the sensor sees something, faint green where it sees nothing.
_RAY_HIT = (0.84, 0.15, 0.16, 1.0)
_RAY_CLEAR = (0.17, 0.63, 0.17, 0.5)


def obstacle_outline(obstacle: dict[str, Any]) -> tuple[str, Any]:
    """An obstacle dict (the map schema's) as ``("circle", (center, radius))`` or
    ``("polygon", vertices)``: what a drawing needs."""
    shape = obstacle["shape"]
    if shape == "circle":
        return "circle", (tuple(obstacle["center"]), float(obstacle["radius"]))
    if shape == "box":
        (cx, cy), (hx, hy) = obstacle["center"], obstacle["half_extents"]
        a = float(obstacle.get("angle", 0.0))
        c, s = math.cos(a), math.sin(a)
        corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
        return "polygon", [(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners]
    if shape == "polygon":
        return "polygon", [tuple(p) for p in obstacle["points"]]
    if shape == "wall":
        (x0, y0), (x1, y1) = obstacle["from"], obstacle["to"]
        length = math.hypot(x1 - x0, y1 - y0)
        nx, ny = -(y1 - y0) / length * obstacle["thickness"] / 2, (x1 - x0) / length * obstacle["thickness"] / 2
        return "polygon", [(x0 + nx, y0 + ny), (x1 + nx, y1 + ny), (x1 - nx, y1 - ny), (x0 - nx, y0 - ny)]
    raise ValueError(f"unknown obstacle shape {shape!r}")


def draw_map(
    ax: Axes, map: Map, *, obstacle_colour: str = "#777777", mover_colour: str = "#4c78a8"
) -> list[Any]:
    """The arena to scale on ``ax``: the walls, the floor and every obstacle, with the axes
    spanning the walls at equal aspect. Frames and figures both draw their map with it.

    Moving obstacles are drawn in ``mover_colour`` where the map places them; their patches are
    returned, in obstacle order (the order of ``Env.mover_indices``), for a frame to move."""
    from matplotlib import patches

    t = map.wall_thickness
    ax.add_patch(patches.Rectangle((-t, -t), map.width + 2 * t, map.height + 2 * t, color="#555555", zorder=0))
    ax.add_patch(patches.Rectangle((0, 0), map.width, map.height, color="white", zorder=0))
    movers = []
    for obstacle in map.obstacles:
        kind, geometry = obstacle_outline(obstacle)
        colour = mover_colour if "motion" in obstacle else obstacle_colour
        patch: patches.Patch
        if kind == "circle":
            patch = patches.Circle(geometry[0], geometry[1], color=colour, zorder=1)
        else:
            patch = patches.Polygon(geometry, closed=True, color=colour, zorder=1)
        ax.add_patch(patch)
        if "motion" in obstacle:
            movers.append(patch)
    ax.set_xlim(-t, map.width + t)
    ax.set_ylim(-t, map.height + t)
    ax.set_aspect("equal")
    return movers


class Renderer:
    """One figure of one map; :meth:`draw` moves the robot, rays and trail and returns a frame."""

    def __init__(
        self,
        map: Map,
        robot_radius: float,
        sensor_angles_deg: Sequence[float],
        sensor_range: float,
        *,
        interactive: bool = False,
        width: int = FRAME_WIDTH,
    ) -> None:
        from matplotlib import patches
        from matplotlib.collections import LineCollection

        self.interactive = interactive
        t = map.wall_thickness
        span_x, span_y = map.width + 2 * t, map.height + 2 * t
        size = (width / _DPI, width * span_y / span_x / _DPI)
        if interactive:
            import matplotlib.pyplot as plt

            plt.ion()
            self.fig = plt.figure(figsize=size, dpi=_DPI)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=size, dpi=_DPI)
            FigureCanvasAgg(self.fig)
        ax = self.fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.axis("off")
        # Each mover's patch with where the map draws it: frames move it by an offset.
        self.movers = [
            (p, p.center if isinstance(p, patches.Circle) else np.array(p.get_xy())) for p in draw_map(ax, map)
        ]
        (self.trail,) = ax.plot([], [], color="#1f77b4", linewidth=1.0, alpha=0.6, zorder=2)
        self.rays = LineCollection([], linewidths=0.8, zorder=3)
        ax.add_collection(self.rays)
        self.body = patches.Circle((0.0, 0.0), robot_radius, facecolor="#ff7f0e", edgecolor="black", zorder=4)
        ax.add_patch(self.body)
        (self.heading,) = ax.plot([], [], color="black", linewidth=1.5, zorder=5)
        self.radius = robot_radius
        self.angles = np.radians(np.asarray(sensor_angles_deg, dtype=np.float64))
        self.range = sensor_range

    def draw(
        self,
        pose: Sequence[float],
        distances: npt.NDArray[np.float32],
        trail: Sequence[tuple[float, float]] = (),
        mover_offsets: npt.ArrayLike | None = None,
    ) -> None:
        """Move the robot to ``pose``, draw its rays to ``distances`` (metres from the body), and
        move each moving obstacle by its row of ``mover_offsets`` (``(movers, 2)`` metres from
        where the map places it: ``Env.mover_positions() - Env.mover_origins``)."""
        if mover_offsets is not None:
            for (patch, origin), (dx, dy) in zip(self.movers, np.asarray(mover_offsets, dtype=np.float64)):
                if isinstance(origin, tuple):
                    patch.center = (origin[0] + dx, origin[1] + dy)
                else:
                    patch.set_xy(origin + (dx, dy))
        x, y, theta = (float(v) for v in pose)
        self.body.center = (x, y)
        self.heading.set_data([x, x + self.radius * math.cos(theta)], [y, y + self.radius * math.sin(theta)])
        bearings = theta + self.angles
        reach = self.radius + np.asarray(distances, dtype=np.float64)
        ends = np.stack([x + reach * np.cos(bearings), y + reach * np.sin(bearings)], axis=1)
        starts = np.broadcast_to([x, y], ends.shape)
        self.rays.set_segments(list(np.stack([starts, ends], axis=1)))
        seen = np.asarray(distances) < self.range - 1e-6
        self.rays.set_colors([_RAY_HIT if s else _RAY_CLEAR for s in seen])
        if len(trail):
            xs, ys = zip(*trail)
            self.trail.set_data(xs, ys)
        else:
            self.trail.set_data([], [])

    def draw_robots(
        self,
        poses: npt.ArrayLike,
        distances: Sequence[npt.NDArray[np.float32]],
        trails: Sequence[Sequence[tuple[float, float]]] = (),
        mover_offsets: npt.ArrayLike | None = None,
    ) -> None:
        """:meth:`draw` for several robots in one world: robot ``k`` at row ``k`` of ``poses``
        with its rays to ``distances[k]`` and its trail ``trails[k]``; robot 0 keeps the
        one-robot colours, the others take the next ones of matplotlib's cycle."""
        from matplotlib import patches
        from matplotlib.collections import LineCollection

        poses = np.asarray(poses, dtype=np.float64)
        if not hasattr(self, "_others"):
            self._others: list[tuple[Any, Any, Any, Any]] = []
        ax = self.fig.axes[0]
        while len(self._others) < len(poses) - 1:
            colour = f"C{(len(self._others) + 2) % 10}"
            body = patches.Circle((0.0, 0.0), self.radius, facecolor=colour, edgecolor="black", zorder=4)
            ax.add_patch(body)
            (heading,) = ax.plot([], [], color="black", linewidth=1.5, zorder=5)
            (trail,) = ax.plot([], [], color=colour, linewidth=1.0, alpha=0.6, zorder=2)
            rays = LineCollection([], linewidths=0.8, zorder=3)
            ax.add_collection(rays)
            self._others.append((body, heading, trail, rays))
        first_trail = trails[0] if len(trails) else ()
        self.draw(poses[0], distances[0], first_trail, mover_offsets)
        own = (self.body, self.heading, self.trail, self.rays)
        for k, (x, y, theta) in enumerate(poses[1:], start=1):
            body, heading, trail, rays = self._others[k - 1]
            self.body, self.heading, self.trail, self.rays = body, heading, trail, rays
            self.draw((x, y, theta), distances[k], trails[k] if k < len(trails) else ())
        self.body, self.heading, self.trail, self.rays = own

    def rgb(self) -> npt.NDArray[np.uint8]:
        """The current frame, uint8 ``(height, width, 3)``."""
        canvas = self.fig.canvas
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()  # type: ignore[attr-defined]

    def show(self, fps: float) -> None:
        """Show the frame in the window (``human`` mode), at about ``fps`` frames per second."""
        import matplotlib.pyplot as plt

        self.fig.canvas.draw_idle()
        plt.pause(1.0 / fps)

    def close(self) -> None:
        """Close the figure."""
        if self.interactive:
            import matplotlib.pyplot as plt

            plt.close(self.fig)
