"""The training grammar and the held-out families: pure functions of the seed, every element
and structure kind drawn over a few hundred seeds, scenes that load and keep start and goal
clear, held-out geometry the grammar does not draw, and an expert that flies them."""

import json
from collections import Counter

import numpy as np
import pytest

from pilot.planners import make
from pilot.sim import run_episode
from pilot.world import Arena, Box, Cylinder, make_arena
from pilot.world.grammar import ELEMENTS, GRAMMAR, STRUCTURES, composition
from pilot.world.heldout import FAMILIES
from pilot.world.layout import LAYOUTS, wall

NAMES = ["grammar", *FAMILIES]


@pytest.mark.parametrize("name", NAMES)
def test_a_scene_is_a_pure_function_of_its_seed_and_loads_back(name):
    a, b = make_arena("quadrotor", name, 11), make_arena("quadrotor", name, 11)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    assert json.dumps(a.to_dict()) != json.dumps(make_arena("quadrotor", name, 12).to_dict())
    again = Arena.from_json(json.dumps(a.to_dict()))
    np.testing.assert_array_equal(again.packed[1], a.packed[1])


@pytest.mark.parametrize("name", NAMES)
def test_start_and_goal_are_inside_and_clear_in_every_scene(name):
    for seed in range(25):
        arena = make_arena("quadrotor", name, seed)
        arena.check_scene()
        assert len(arena.obstacles) > 0
        assert np.all(arena.sdf(np.stack([arena.start, arena.goal])) >= 1.0 - 1e-9)


def test_every_element_and_structure_kind_is_drawn_over_300_seeds():
    kinds, structures = Counter(), Counter()
    for seed in range(300):
        drawn = composition(np.random.default_rng(seed))
        kinds.update(drawn.kinds)
        structures.update(drawn.structures)
    assert set(kinds) == set(ELEMENTS) == set(GRAMMAR["kinds_p"])
    assert set(structures) == set(STRUCTURES) == set(GRAMMAR["structure_kinds"])
    assert min(kinds.values()) >= 30 and min(structures.values()) >= 20


def test_grammar_scenes_hold_tilted_boxes_and_horizontal_beams():
    tilted = beams = 0
    for seed in range(60):
        for o in make_arena("quadrotor", "grammar", seed).obstacles:
            if isinstance(o, Box):
                tilted += o.pitch != 0.0 or o.roll != 0.0
            elif isinstance(o, Cylinder):
                beams += abs(o.axis[2]) < 1e-9
    assert tilted > 20 and beams > 10


def test_a_door_is_an_opening_from_the_ground():
    lay = LAYOUTS["quadrotor"]
    door, window = wall(8.0, [(0.0, 1.1, 1.0, 2.2)], lay), wall(8.0, [(0.0, 1.5, 1.0, 1.0)], lay)
    assert len(door) == 3 and len(window) == 4  # no piece below the door
    inside = np.array([[8.0, 0.0, 0.3], [8.0, 0.0, 2.0]])
    assert np.all(Arena("quadrotor", "door", 0, [0, 0, 1.5], [20, 0, 1.5], lay.bounds,
                        door).sdf(inside) > 0)


def test_the_held_out_geometry_is_of_kinds_the_grammar_does_not_draw():
    """The colonnade's pillars stand on one lattice: most have two or more neighbours at
    their nearest distance; the grammar's trunks stand anywhere (one, if any)."""
    def on_lattice(name: str) -> float:
        shares = []
        for seed in range(5):
            arena = make_arena("quadrotor", name, seed)
            xy = np.array([o.center[:2] for o in arena.obstacles if isinstance(o, Cylinder)
                           and o.axis[2] == 1.0 and o.center[2] == 2.0]).reshape(-1, 2)
            if len(xy) >= 3:
                d = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(len(xy)) * 1e9
                ties = (d <= d.min(axis=1, keepdims=True) * 1.01).sum(axis=1)
                shares.append(np.mean(ties >= 2))
        return float(np.mean(shares))

    assert on_lattice("colonnade") > 0.5 > 0.1 > on_lattice("grammar")


@pytest.mark.parametrize("name", NAMES)
def test_the_expert_flies_a_scene_of_each_family(name):
    log = run_episode(make("expert"), make_arena("quadrotor", name, 1000), 1000)
    assert log.outcome == "success", log.outcome
