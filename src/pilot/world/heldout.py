"""Held-out scene families of the quadrotor: geometry of kinds that neither the training
grammar (:mod:`pilot.world.grammar`) nor the evaluation arenas draw, to ask whether a
planner flies scenes nobody drew for it. Never used for training; seeds 1000–1099 report
(``pilot evaluate``'s default), seeds from 5000 choose models (validation).

- ``colonnade``: pillars on a regular lattice (square or round, U[0.3, 0.6] m across,
  spacing U[1.7, 2.4] m, the lattice turned U[0, 45°]), a fifth of them missing;
- ``stairwell``: 2–3 stairwells along the path, each a core column with six landings
  (level slabs 2.2 × 2.2 × 0.15 m) spiralling around it a quarter turn and 0.45 m up at a
  time, so that the free space between them climbs;
- ``room``: a hall 6–8 m wide (side walls along the whole arena) split into 2–3 rooms by cross
  walls, each with one doorway from the floor (0.9–1.4 m wide, 2.0–2.4 m tall), furnished
  with tables (a top on four legs), shelves against the walls and chairs;
- ``undergrowth``: a forest of trunks (r U[0.1, 0.35] m) carrying branches (thin cylinders
  growing out of the trunk at 1–3 m), over undergrowth (low yawed boxes on the ground,
  0.3–1.0 m tall).

World frame, metres; obstacles keep 1 m from start and goal like every arena's.
"""

from __future__ import annotations

import math

import numpy as np

from pilot.world.layout import WALL_THICKNESS_M, Layout, Scene, scatter, station, xy
from pilot.world.primitives import Box, Cylinder, Primitive


def _endpoints(rng: np.random.Generator, lay: Layout, y_max: float = 1.0
               ) -> tuple[np.ndarray, np.ndarray]:
    start = np.array([lay.start_x, rng.uniform(-y_max, y_max), lay.altitude])
    goal = np.array([lay.goal_x, rng.uniform(-y_max, y_max), lay.altitude])
    return start, goal


def _clear(pieces: list[Primitive], start: np.ndarray, goal: np.ndarray,
           keep_out: float) -> list[Primitive]:
    ends = np.stack([start, goal])
    return [p for p in pieces if np.all(p.sdf(ends) >= keep_out)]


def colonnade(rng: np.random.Generator, lay: Layout) -> Scene:
    """held out: pillars on a regular turned lattice, a fifth missing"""
    start, goal = _endpoints(rng, lay)
    spacing, turn = rng.uniform(1.7, 2.4), rng.uniform(0.0, math.pi / 4)
    side, square = rng.uniform(0.3, 0.6), rng.random() < 0.5
    c, s = math.cos(turn), math.sin(turn)
    centre = np.array([(lay.region_x[0] + lay.region_x[1]) / 2, 0.0])
    reach = int(math.hypot(lay.region_x[1] - lay.region_x[0], 12.0) / spacing / 2) + 1
    pillars: list[Primitive] = []
    for i in range(-reach, reach + 1):
        for j in range(-reach, reach + 1):
            x, y = centre + spacing * np.array([c * i - s * j, s * i + c * j])
            inside = lay.region_x[0] <= x <= lay.region_x[1] and \
                lay.region_y[0] <= y <= lay.region_y[1]
            if not inside or rng.random() < 0.2:
                continue
            pillars.append(Box((x, y, lay.obstacle_top / 2), (side, side, lay.obstacle_top),
                               turn) if square else
                           Cylinder((x, y, lay.obstacle_top / 2), (0, 0, 1), side / 2,
                                    lay.obstacle_top))
    return Scene(start, goal, _clear(pillars, start, goal, lay.keep_out))


def stairwell(rng: np.random.Generator, lay: Layout) -> Scene:
    """held out: 2–3 stairwells, landings spiralling up around a core column"""
    start, goal = _endpoints(rng, lay)
    count = int(rng.integers(2, 4))
    pieces: list[Primitive] = []
    for k in range(count):
        cx = station(rng, lay, k, count, 0.8)
        cy = rng.uniform(-2.0, 2.0)
        core = rng.uniform(0.4, 0.8)
        pieces.append(Box((cx, cy, lay.obstacle_top / 2), (core, core, lay.obstacle_top)))
        turn0 = rng.uniform(0.0, 2 * math.pi)
        for step in range(6):
            angle = turn0 + step * math.pi / 2
            offset = (core / 2 + 1.1) * np.array([math.cos(angle), math.sin(angle)])
            z = 0.35 + 0.45 * step
            pieces.append(Box((cx + offset[0], cy + offset[1], z), (2.2, 2.2, 0.15), angle))
    return Scene(start, goal, _clear(pieces, start, goal, lay.keep_out))


def _table(rng: np.random.Generator, x: float, y: float) -> list[Primitive]:
    length, width, height = rng.uniform(0.8, 1.8), rng.uniform(0.6, 1.0), rng.uniform(0.7, 1.1)
    yaw = rng.uniform(0.0, math.pi)
    c, s = math.cos(yaw), math.sin(yaw)
    parts: list[Primitive] = [Box((x, y, height - 0.025), (length, width, 0.05), yaw)]
    for a in (-1.0, 1.0):
        for b in (-1.0, 1.0):
            dx, dy = a * (length / 2 - 0.05), b * (width / 2 - 0.05)
            parts.append(Cylinder((x + c * dx - s * dy, y + s * dx + c * dy, height / 2 - 0.025),
                                  (0, 0, 1), 0.03, height - 0.05))
    return parts


def doorway_wall(x: float, half: float, door: float, width: float, height: float,
                 top: float) -> list[Primitive]:
    """A wall across y ∈ [−half, half] at ``x``, from the floor to ``top``, with a doorway
    from the floor centred at y = ``door``, ``width`` wide and ``height`` tall (m): the
    pieces beside it and the lintel above it."""
    lo, hi = door - width / 2, door + width / 2
    t = WALL_THICKNESS_M
    return [Box((x, (-half + lo) / 2, top / 2), (t, lo + half, top)),
            Box((x, (hi + half) / 2, top / 2), (t, half - hi, top)),
            Box((x, door, (height + top) / 2), (t, width, top - height))]


def room(rng: np.random.Generator, lay: Layout) -> Scene:
    """held out: a hall split into 2–3 rooms by walls with doorways from the floor, tables,
    shelves and chairs"""
    start, goal = _endpoints(rng, lay)
    half = rng.uniform(3.0, 4.0)  # the hall's half width
    x0, x1 = lay.bounds.x[0] - 0.5, lay.bounds.x[1] + 0.5  # no way around the hall
    top = lay.obstacle_top
    pieces: list[Primitive] = [
        Box(((x0 + x1) / 2, sign * (half + WALL_THICKNESS_M / 2), top / 2),
            (x1 - x0, WALL_THICKNESS_M, top)) for sign in (-1.0, 1.0)]
    rooms = int(rng.integers(2, 4))
    rx0, rx1 = lay.region_x
    for k in range(1, rooms):
        x = rx0 + k * (rx1 - rx0) / rooms + rng.uniform(-1.0, 1.0)
        width, height = rng.uniform(0.9, 1.4), rng.uniform(2.0, 2.4)
        door = rng.uniform(-half + width / 2 + 0.3, half - width / 2 - 0.3)
        pieces += doorway_wall(x, half, door, width, height, top)
    furniture: list[Primitive] = []
    for _ in range(int(rng.integers(3, 7))):
        x, y = rng.uniform(rx0, rx1), rng.uniform(-half + 0.8, half - 0.8)
        furniture += _table(rng, x, y)
    for _ in range(int(rng.integers(2, 5))):  # shelves against the side walls
        x, sign = rng.uniform(rx0, rx1), float(rng.choice([-1.0, 1.0]))
        depth, height = rng.uniform(0.3, 0.5), rng.uniform(1.5, 2.5)
        furniture.append(Box((x, sign * (half - depth / 2), height / 2),
                             (rng.uniform(0.8, 2.0), depth, height)))
    for _ in range(int(rng.integers(2, 6))):  # chairs
        x, y = rng.uniform(rx0, rx1), rng.uniform(-half + 0.5, half - 0.5)
        furniture.append(Box((x, y, 0.45), (0.45, 0.45, 0.9), rng.uniform(0.0, math.pi)))
    return Scene(start, goal, pieces + _clear(furniture, start, goal, lay.keep_out))


def _tree(rng: np.random.Generator, lay: Layout) -> list[Primitive]:
    x, y = xy(rng, lay)
    radius = rng.uniform(0.1, 0.35)
    parts: list[Primitive] = [Cylinder((x, y, lay.obstacle_top / 2), (0, 0, 1), radius,
                                       lay.obstacle_top)]
    for _ in range(int(rng.integers(0, 4))):
        azimuth, rise = rng.uniform(0.0, 2 * math.pi), rng.uniform(-0.3, 0.6)
        axis = np.array([math.cos(azimuth), math.sin(azimuth), rise])
        axis /= np.linalg.norm(axis)
        length, z = rng.uniform(0.5, 1.5), rng.uniform(1.0, 3.0)
        parts.append(Cylinder(np.array([x, y, z]) + axis * (radius + length / 2), axis,
                              rng.uniform(0.03, 0.08), length))
    return parts


def undergrowth(rng: np.random.Generator, lay: Layout) -> Scene:
    """held out: trunks carrying branches over low undergrowth boxes"""
    start, goal = _endpoints(rng, lay)
    trees: list[Primitive] = []
    for _ in range(round(lay.region_area / 9)):
        tree = _tree(rng, lay)
        if len(_clear(tree, start, goal, lay.keep_out)) == len(tree):  # whole trees only
            trees += tree

    def bush(r: np.random.Generator, lay_: Layout) -> Primitive:
        bx, by = xy(r, lay_)
        height = r.uniform(0.3, 1.0)
        return Box((bx, by, height / 2), (r.uniform(0.3, 1.2), r.uniform(0.3, 1.2), height),
                   r.uniform(0.0, math.pi))

    bushes = scatter(rng, lay, start, goal, round(lay.region_area / 8), bush)
    return Scene(start, goal, trees + bushes)


FAMILIES = {"colonnade": colonnade, "stairwell": stairwell, "room": room,
            "undergrowth": undergrowth}
