"""Scenes after the paper's real-world flights (§V): an indoor room, a wood and a pillar
field, for the quadrotor. Like the held-out families they are never trained on; they are
built from the same primitives, in the quadrotor's arena bounds.

- ``indoor``: a 9 × 5 m room, 3 m high (its walls close it in), split by a partition wall
  with a doorway (0.9–1.3 m wide, 2.0–2.4 m tall) at x U[4, 5.5] m, with 4–7 rectangular
  prisms (0.4–0.9 m sides, floor to ceiling, yawed) around it; start 1.5 m from one end
  wall, the goal 6.5 m further on;
- ``wood``: 15 m through trees (the undergrowth family's trees without the bushes: trunks
  r U[0.1, 0.35] m carrying 0–3 branches; one tree per 7 m² of the 11 × 12 m strip between
  start and goal);
- ``pillars``: a field of square and round pillars (0.4–0.8 m across, one per 8 m² of the
  20 m arena's 14 × 12 m obstacle region), placed at random.

World frame, metres; obstacles keep 1 m from start and goal.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pilot.world.heldout import _clear, _tree, doorway_wall
from pilot.world.layout import WALL_THICKNESS_M, Layout, Scene, scatter, xy
from pilot.world.primitives import Box, Cylinder, Primitive

ROOM_LENGTH_M, ROOM_WIDTH_M, ROOM_HEIGHT_M = 9.0, 5.0, 3.0
INDOOR_GOAL_M, WOOD_LENGTH_M = 6.5, 15.0


def indoor(rng: np.random.Generator, lay: Layout) -> Scene:
    """the paper's indoor room: prisms and a doorway in a 9 × 5 m room"""
    x0, half, top = 0.0, ROOM_WIDTH_M / 2, ROOM_HEIGHT_M + 0.5  # walls past the ceiling bound
    x1 = x0 + ROOM_LENGTH_M
    t = WALL_THICKNESS_M
    z = rng.uniform(1.0, 1.8)
    start = np.array([x0 + 1.25, rng.uniform(-1.0, 1.0), z])
    dy = rng.uniform(-1.0, 1.0) - start[1]
    goal = start + np.array([math.sqrt(INDOOR_GOAL_M ** 2 - dy ** 2), dy, 0.0])
    walls: list[Primitive] = [
        Box(((x0 + x1) / 2, s * (half + t / 2), top / 2), (ROOM_LENGTH_M + 2 * t, t, top))
        for s in (-1.0, 1.0)]
    walls += [Box((x - s * t / 2, 0.0, top / 2), (t, ROOM_WIDTH_M, top))
              for x, s in ((x0, 1.0), (x1, -1.0))]
    x = rng.uniform(4.0, 5.5)
    width, height = rng.uniform(0.9, 1.3), rng.uniform(2.0, 2.4)
    door = rng.uniform(-half + width / 2 + 0.4, half - width / 2 - 0.4)
    walls += doorway_wall(x, half, door, width, height, top)
    prisms: list[Primitive] = []
    for _ in range(int(rng.integers(4, 8))):
        px, py = rng.uniform(x0 + 0.8, x1 - 0.8), rng.uniform(-half + 0.6, half - 0.6)
        if abs(px - x) < 0.9:  # not in the doorway's approach
            continue
        prisms.append(Box((px, py, top / 2), (rng.uniform(0.4, 0.9), rng.uniform(0.4, 0.9),
                                              top), rng.uniform(0.0, math.pi / 2)))
    return Scene(start, goal, walls + _clear(prisms, start, goal, lay.keep_out))


def wood(rng: np.random.Generator, lay: Layout) -> Scene:
    """the paper's wood: about 15 m through trees"""
    start = np.array([lay.start_x, rng.uniform(-1.0, 1.0), lay.altitude])
    goal = np.array([lay.start_x + WOOD_LENGTH_M, rng.uniform(-1.0, 1.0), lay.altitude])
    strip = replace(lay, goal_x=goal[0], region_x=(lay.start_x + 2.0, goal[0] - 2.0))
    trees: list[Primitive] = []
    for _ in range(round(strip.region_area / 7)):
        tree = _tree(rng, strip)
        if len(_clear(tree, start, goal, lay.keep_out)) == len(tree):  # whole trees only
            trees += tree
    return Scene(start, goal, trees)


def pillars(rng: np.random.Generator, lay: Layout) -> Scene:
    """the paper's pillar field: square and round pillars at random"""
    start = np.array([lay.start_x, rng.uniform(-1.0, 1.0), lay.altitude])
    goal = np.array([lay.goal_x, rng.uniform(-1.0, 1.0), lay.altitude])

    def pillar(r: np.random.Generator, lay_: Layout) -> Primitive:
        x, y = xy(r, lay_)
        side, top = r.uniform(0.4, 0.8), lay_.obstacle_top
        if r.random() < 0.5:
            return Box((x, y, top / 2), (side, side, top), r.uniform(0.0, math.pi / 2))
        return Cylinder((x, y, top / 2), (0, 0, 1), side / 2, top)

    return Scene(start, goal, scatter(rng, lay, start, goal, round(lay.region_area / 8),
                                      pillar))


FAMILIES = {"indoor": indoor, "wood": wood, "pillars": pillars}
