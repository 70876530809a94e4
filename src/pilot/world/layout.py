"""Where the quadrotor's and the fixed-wing's arenas put start, goal and obstacles
(:class:`Layout`, :data:`LAYOUTS`), and the placement helpers every scene family shares:
scattering primitives clear of start and goal, and walls across the flight region with
rectangular openings. World frame, metres.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pilot.geometry.bounds import Bounds
from pilot.world.primitives import Box, Primitive

WALL_THICKNESS_M = 0.2
MAX_PLACEMENT_TRIES = 1000


@dataclass(frozen=True)
class Layout:
    """Where a platform's arenas put start, goal and obstacles (m)."""

    start_x: float
    goal_x: float
    endpoint_y: float  # start and goal y ~ U[-endpoint_y, endpoint_y]
    altitude: float  # start and goal z
    region_x: tuple[float, float]
    region_y: tuple[float, float]
    bounds: Bounds
    obstacle_top: float  # obstacles stand on z = 0 and reach this height
    keep_out: float  # minimum distance from start and goal to any obstacle
    radius: tuple[float, float]  # cylinder radius range

    @property
    def region_area(self) -> float:
        return (self.region_x[1] - self.region_x[0]) * (self.region_y[1] - self.region_y[0])


LAYOUTS = {
    "quadrotor": Layout(0.0, 20.0, 1.0, 1.5, (3.0, 17.0), (-6.0, 6.0),
                        Bounds((-2.0, 22.0), (-8.0, 8.0), (0.5, 3.0)), 4.0, 1.0,
                        (0.15, 0.35)),
    "fixedwing": Layout(0.0, 100.0, 5.0, 10.0, (10.0, 90.0), (-30.0, 30.0),
                        Bounds((-10.0, 110.0), (-40.0, 40.0), (5.0, 15.0)), 30.0, 5.0,
                        (1.0, 3.0)),
}

Draw = Callable[[np.random.Generator, Layout], Primitive]


@dataclass(frozen=True)
class Scene:
    """What a scene family draws: start and goal float[3] (m), the obstacles, the start's
    heading (rad; None: toward the goal) and speed (m/s)."""

    start: np.ndarray
    goal: np.ndarray
    obstacles: list[Primitive]
    start_yaw: float | None = None
    start_speed: float = 0.0


#: a scene family: a whole scene from the arena's generator
SceneDraw = Callable[[np.random.Generator, Layout], Scene]


def xy(rng: np.random.Generator, lay: Layout) -> tuple[float, float]:
    return rng.uniform(*lay.region_x), rng.uniform(*lay.region_y)


def station(rng: np.random.Generator, lay: Layout, k: int, count: int,
            jitter_m: float = 1.0) -> float:
    """The x (m) of the k-th of ``count`` structures along the obstacle region: evenly spaced
    stations, each moved by U[±``jitter_m``] (one draw of ``rng``)."""
    x0, x1 = lay.region_x
    return x0 + (k + 0.5) * (x1 - x0) / count + rng.uniform(-jitter_m, jitter_m)


def scatter(rng: np.random.Generator, lay: Layout, start: np.ndarray, goal: np.ndarray,
             count: int, draw: Draw) -> list[Primitive]:
    """``count`` primitives from ``draw``, each redrawn until it keeps clear of start/goal."""
    ends = np.stack([start, goal])
    out = []
    for _ in range(count):
        for _ in range(MAX_PLACEMENT_TRIES):
            candidate = draw(rng, lay)
            if np.all(candidate.sdf(ends) >= lay.keep_out):
                out.append(candidate)
                break
        else:  # only reachable with a layout whose region covers start or goal
            raise RuntimeError("could not place an obstacle clear of start and goal")
    return out


def wall(x: float, openings: list[tuple[float, float, float, float]], lay: Layout
          ) -> list[Primitive]:
    """A wall across the whole flight region at ``x``, 0.2 m thick, from the ground to the
    obstacle top, with rectangular ``openings`` (centre y, centre z, width, height; m; not
    overlapping in y), stored as boxes: the full-height pieces beside the openings (from
    low y to high y), then one piece below and one above each opening."""
    top = lay.obstacle_top
    openings = sorted(openings)
    edges = [lay.bounds.y[0] - 0.5]
    for gy, _, width, _ in openings:
        edges += [gy - width / 2, gy + width / 2]
    edges.append(lay.bounds.y[1] + 0.5)
    pieces = [((ya, yb), (0.0, top)) for ya, yb in zip(edges[::2], edges[1::2], strict=True)]
    for gy, gz, width, height in openings:
        pieces += [((gy - width / 2, gy + width / 2), (0.0, gz - height / 2)),
                   ((gy - width / 2, gy + width / 2), (gz + height / 2, top))]
    return [Box((x, (ya + yb) / 2, (za + zb) / 2), (WALL_THICKNESS_M, yb - ya, zb - za), 0.0)
            for (ya, yb), (za, zb) in pieces if zb - za > 0.0]  # a door has none below


def opening_z(rng: np.random.Generator, lay: Layout, height: float) -> float:
    """An opening's centre height: within the flight band with 0.15 m to spare."""
    return rng.uniform(lay.bounds.z[0] + height / 2 + 0.15, lay.bounds.z[1] - height / 2 - 0.15)
