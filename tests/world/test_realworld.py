"""pilot.world.realworld: the scenes after the paper's real-world flights keep their stated
dimensions — the indoor room closed in, its goal 6.5 m from the start through a doorway;
the wood 15 m long; the pillar field's pillars of the stated sizes — with start and goal
clear of every obstacle by the keep-out and inside the bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pilot.world import Box, Cylinder, make_arena
from pilot.world.arenas import LAYOUTS
from pilot.world.realworld import FAMILIES, INDOOR_GOAL_M, ROOM_LENGTH_M, ROOM_WIDTH_M

LAY = LAYOUTS["quadrotor"]


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_start_and_goal_are_clear_and_inside(name):
    for seed in range(5):
        arena = make_arena("quadrotor", name, seed)
        ends = np.stack([arena.start, arena.goal])
        assert np.all(arena.sdf(ends) >= LAY.keep_out)
        assert arena.bounds.contains(ends).all()


def test_the_indoor_room_is_closed_and_its_goal_is_six_and_a_half_metres_on():
    for seed in range(5):
        arena = make_arena("quadrotor", "indoor", seed)
        assert np.linalg.norm(arena.goal - arena.start) == pytest.approx(INDOOR_GOAL_M)
        # horizontal rays from the start in every direction hit a wall within the room
        angles = np.linspace(0, 2 * math.pi, 72, endpoint=False)
        directions = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(72)])
        hits = arena.raycast(np.tile(arena.start, (72, 1)), directions, 100.0)
        assert np.all(hits <= math.hypot(ROOM_LENGTH_M, ROOM_WIDTH_M))
        # one partition wall between start and goal, with a doorway: three boxes at one x
        xs = [round(o.center[0], 6) for o in arena.obstacles if isinstance(o, Box)
              and arena.start[0] < o.center[0] < arena.goal[0] and o.size[0] < 0.25]
        assert max(xs.count(x) for x in set(xs)) == 3


def test_the_wood_is_fifteen_metres_of_trees():
    for seed in range(5):
        arena = make_arena("quadrotor", "wood", seed)
        assert arena.goal[0] - arena.start[0] == pytest.approx(15.0)
        trunks = [o for o in arena.obstacles if isinstance(o, Cylinder) and o.axis[2] == 1]
        assert len(trunks) >= 10
        assert all(arena.start[0] + 1.5 <= t.center[0] <= arena.goal[0] - 1.5 for t in trunks)


def test_the_pillars_are_square_and_round_of_the_stated_sizes():
    kinds = set()
    for seed in range(5):
        for o in make_arena("quadrotor", "pillars", seed).obstacles:
            kinds.add(type(o))
            across = o.radius * 2 if isinstance(o, Cylinder) else o.size[0]
            assert 0.4 <= across <= 0.8
    assert kinds == {Box, Cylinder}
