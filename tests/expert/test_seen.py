import itertools

import numpy as np
import pytest

from pilot.expert.seen import SeenSurface, blocks
from pilot.planners import make
from pilot.sensors.depth import DepthCamera
from pilot.sim import Episode, EpisodeConfig, run_episode
from pilot.world import Arena, Box, Cylinder, make_arena
from pilot.world.arenas import LAYOUTS

SMALL = EpisodeConfig(depth_height=32, depth_width=56)
BOUNDS = LAYOUTS["quadrotor"].bounds
LEVEL = np.eye(3)  # body = world: the camera looks along +x


def two_walls() -> Arena:
    """A near wall (x = 3 m, y ∈ [-1, 1]) hiding part of a far one (x = 6 m, y ∈ [-4, 4])."""
    near = Box((3.0, 0.0, 1.5), (0.2, 2.0, 3.0))
    far = Box((6.0, 0.0, 1.5), (0.2, 8.0, 3.0))
    return Arena("quadrotor", "walls", 0, np.array([0.0, 0.0, 1.5]),
                 np.array([20.0, 0.0, 1.5]), BOUNDS, [near, far])


def test_seen_points_are_the_first_surface_along_their_ray():
    """Cross-check against ray casting: a newly seen point is where the arena's ray toward it
    first hits (within the tolerance), and a point inside the field of view that a nearer
    surface hides is never seen."""
    arena = two_walls()
    camera = DepthCamera.for_platform("quadrotor", height=32, width=56)
    surface = SeenSurface(arena.surface_points(0.2), arena.bounds, camera, 0.2)
    position = np.array([0.0, 0.0, 1.5])
    new = surface.update(camera.render(arena, position, LEVEL), position, LEVEL)
    assert len(new) > 100
    origin, _ = camera.pose(position, LEVEL)
    distance = np.linalg.norm(new - origin, axis=1)
    hit = arena.raycast(np.tile(origin, (len(new), 1)), (new - origin) / distance[:, None])
    assert np.all(hit >= distance - 0.35)  # nothing nearer along the ray
    # the far wall's front face straight behind the near one is hidden
    hidden = (np.abs(surface.cloud_w[:, 0] - 5.9) < 0.01) & (np.abs(surface.cloud_w[:, 1]) < 0.5)
    assert hidden.any() and not surface.seen[hidden].any()
    # the far wall's front face beside the near one is seen
    beside = (np.abs(surface.cloud_w[:, 0] - 5.9) < 0.01) & (surface.cloud_w[:, 1] > 2.5)
    assert surface.seen[beside].any()


def test_seen_stays_seen_and_the_sdf_knows_only_it():
    arena = two_walls()
    camera = DepthCamera.for_platform("quadrotor", height=32, width=56)
    surface = SeenSurface(arena.surface_points(0.2), arena.bounds, camera, 0.2)
    assert not surface.obstacles and np.all(np.isinf(surface.sdf(np.zeros((2, 3)))))
    position = np.array([0.0, 0.0, 1.5])
    surface.update(camera.render(arena, position, LEVEL), position, LEVEL)
    before = surface.seen.copy()
    away = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # facing -y
    surface.update(camera.render(arena, position, away), position, away)
    assert np.all(surface.seen[before])  # memory
    probe = np.array([[2.5, 0.0, 1.5], [5.5, 0.0, 1.5]])  # before each wall's hidden centre
    truth = arena.sdf(probe)
    seen_sdf = surface.sdf(probe)
    assert abs(seen_sdf[0] - truth[0]) < 0.15  # the near wall's face was seen
    assert seen_sdf[1] > truth[1] + 0.5  # the far wall behind it was not


def test_blocks_matches_a_dense_sampling_of_the_polyline():
    rng = np.random.default_rng(0)
    polyline = np.array([[0.0, 0.0, 1.0], [4.0, 1.0, 1.0], [8.0, -1.0, 2.0]])
    samples = np.concatenate([a + np.linspace(0, 1, 2001)[:, None] * (b - a)
                              for a, b in itertools.pairwise(polyline)])
    for _ in range(200):
        point = rng.uniform([-1, -2, 0], [9, 2, 3], size=(1, 3))
        brute = np.linalg.norm(samples - point, axis=1).min() < 0.5
        near_edge = abs(np.linalg.norm(samples - point, axis=1).min() - 0.5) < 0.01
        if not near_edge:
            assert blocks(point, polyline, 0.5) == brute
    assert not blocks(np.zeros((0, 3)), polyline, 0.5)


def test_the_seen_expert_flies_a_narrow_gap_trial_and_refuses_the_fixed_wing():
    arena = make_arena("quadrotor", "narrow_gap", 3)
    log = run_episode(make("expert", knowledge="seen"), arena, 3, config=SMALL)
    assert log.outcome == "success"
    # at the start only the first wall is in range: the guide of the seen expert runs
    # through the walls beyond it (unknown space is free); the privileged guide through none
    seen, privileged = make("expert", knowledge="seen"), make("expert")
    episode = Episode(arena, 3, config=SMALL)
    observation = episode.reset()
    clearance = []
    for planner in (seen, privileged):
        planner.reset(episode.context())
        planner.plan(observation, arena)
        a, b = planner.guide.points[:-1], planner.guide.points[1:]
        dense = (a[:, None] + np.linspace(0, 1, 11)[None, :, None] * (b - a)[:, None])
        clearance.append(arena.sdf(dense.reshape(-1, 3)).min())
    assert clearance[0] < 0 < clearance[1]
    fixedwing = Episode(make_arena("fixedwing", "sparse", 0), 0, config=SMALL)
    fixedwing.reset()
    with pytest.raises(ValueError, match="quadrotor only"):
        make("expert", knowledge="seen").reset(fixedwing.context())
    with pytest.raises(ValueError, match="choose one of: privileged, seen"):
        make("expert", knowledge="all")


def test_an_arena_without_obstacles_sees_nothing():
    arena = Arena("quadrotor", "empty", 0, np.array([0.0, 0.0, 1.5]),
                  np.array([20.0, 0.0, 1.5]), BOUNDS, [Cylinder((40.0, 0.0, 2.0),
                                                                (0.0, 0.0, 1.0), 0.3, 4.0)])
    camera = DepthCamera.for_platform("quadrotor", height=32, width=56)
    surface = SeenSurface(arena.surface_points(0.2), arena.bounds, camera, 0.2)
    position = np.array([0.0, 0.0, 1.5])
    new = surface.update(camera.render(arena, position, LEVEL), position, LEVEL)
    assert len(new) == 0 and not surface.obstacles  # the cylinder is beyond the 7 m range


def test_the_seen_sdf_of_a_fully_seen_box_is_close_to_the_exact_one():
    """Cross-check against the primitive's exact SDF where the guide asks (0.3–2 m out):
    the nearest-sample correction √(r² − s²/2) keeps it within a few centimetres."""
    box = Box((5.0, 0.0, 1.5), (0.2, 3.0, 2.0))
    arena = Arena("quadrotor", "box", 0, np.array([0.0, 0.0, 1.5]), np.array([20.0, 0.0, 1.5]),
                  BOUNDS, [box])
    camera = DepthCamera.for_platform("quadrotor", height=32, width=56)
    surface = SeenSurface(arena.surface_points(0.2), arena.bounds, camera, 0.2)
    surface.mark(np.arange(len(surface.cloud_w)))
    probe = np.random.default_rng(1).uniform([3.0, -3.0, 0.0], [7.0, 3.0, 3.0], (4000, 3))
    truth = arena.sdf(probe)
    probe, truth = probe[(truth > 0.3) & (truth < 2.0)], truth[(truth > 0.3) & (truth < 2.0)]
    error = surface.sdf(probe) - truth
    assert len(probe) > 500 and -0.05 < error.min() and error.max() < 0.03
