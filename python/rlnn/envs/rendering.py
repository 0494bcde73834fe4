"""Drawing a world: :class:`Renderer` makes the envs' frames (drawn in Rust by
:class:`rlnn.FrameRenderer`; ``human`` mode shows them in a pyplot window), and :func:`draw_map`
draws the map on matplotlib axes for figures."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from rlnn._rlnn import FrameRenderer, Map

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: Frame width in pixels (the height follows the arena's aspect ratio).
FRAME_WIDTH = 480
_DPI = 100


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


#: A goal task's episode as a frame draws it: its start ``(x, y)``, its goal ``(x, y)`` and the
#: radius the goal is reached within, metres.
Goal = tuple[Sequence[float], Sequence[float], float]


class Renderer:
    """Frames of one map, drawn by the core (:class:`rlnn.FrameRenderer`); :meth:`draw` places
    the robot, its rays and trail, its goal and the moving obstacles, :meth:`rgb` returns the
    frame and :meth:`show` puts it in a matplotlib window (``human`` mode)."""

    def __init__(
        self,
        map: Map,
        robot_radius: float,
        sensor_angles_deg: Sequence[float],
        sensor_range: float,
        *,
        interactive: bool = False,
        width: int = FRAME_WIDTH,
        lidar: bool = False,
    ) -> None:
        self.interactive = interactive
        self.frames = FrameRenderer(map, robot_radius, list(sensor_angles_deg), sensor_range, width, lidar=lidar)
        # The bare map until the first draw.
        self.frame = self.frames.draw([], [])
        self.fig: Any = None
        if interactive:
            import matplotlib.pyplot as plt

            plt.ion()
            self.fig = plt.figure(figsize=(self.frames.width / _DPI, self.frames.height / _DPI), dpi=_DPI)
            ax = self.fig.add_axes((0.0, 0.0, 1.0, 1.0))
            ax.axis("off")
            self.image = ax.imshow(self.frame, interpolation="nearest")

    @classmethod
    def of(cls, core: Any, *, interactive: bool = False) -> Renderer:
        """The renderer of an :class:`rlnn.Env`'s or :class:`rlnn.Swarm`'s world: its map,
        robot radius and sensors (a LiDAR's beams drawn faint)."""
        lidar = core.config["sensors"].get("kind") == "lidar"
        return cls(core.map, core.robot_radius, core.sensor_angles_deg, core.sensor_reach, interactive=interactive, lidar=lidar)

    def draw(
        self,
        pose: Sequence[float],
        distances: npt.NDArray[np.float32],
        trail: Sequence[tuple[float, float]] = (),
        mover_offsets: npt.ArrayLike | None = None,
        goal: Goal | None = None,
    ) -> None:
        """Move the robot to ``pose``, draw its rays to ``distances`` (metres from the body), and
        move each moving obstacle by its row of ``mover_offsets`` (``(movers, 2)`` metres from
        where the map places it: ``Env.mover_positions() - Env.mover_origins``); under a goal
        task, draw ``goal`` (its episode's start, goal and reach radius) and the shortest path
        from the start."""
        self.draw_robots([pose], [distances], [trail], mover_offsets, None if goal is None else [goal])

    def draw_robots(
        self,
        poses: npt.ArrayLike,
        distances: Sequence[npt.NDArray[np.float32]],
        trails: Sequence[Sequence[tuple[float, float]]] = (),
        mover_offsets: npt.ArrayLike | None = None,
        goals: Sequence[Goal] | None = None,
    ) -> None:
        """:meth:`draw` for several robots in one world: robot ``k`` at row ``k`` of ``poses``
        with its rays to ``distances[k]``, its trail ``trails[k]`` and its goal ``goals[k]``;
        robot 0 keeps the one-robot colours, the others take the next ones of matplotlib's
        cycle."""
        offsets = None if mover_offsets is None else np.asarray(mover_offsets, dtype=np.float32).reshape(-1, 2).tolist()
        self.frame = self.frames.draw(
            np.asarray(poses, dtype=np.float32).reshape(-1, 3).tolist(),
            [np.asarray(d, dtype=np.float32).tolist() for d in distances],
            [list(t) for t in trails],
            offsets,
            None if goals is None else [(tuple(s), tuple(g), float(r)) for s, g, r in goals],
        )

    def rgb(self) -> npt.NDArray[np.uint8]:
        """The current frame, uint8 ``(height, width, 3)``."""
        return self.frame

    def show(self, fps: float) -> None:
        """Show the frame in the window (``human`` mode), at about ``fps`` frames per second."""
        import matplotlib.pyplot as plt

        self.image.set_data(self.frame)
        self.fig.canvas.draw_idle()
        plt.pause(1.0 / fps)

    def close(self) -> None:
        """Close the window, if any."""
        if self.fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self.fig)
            self.fig = None
