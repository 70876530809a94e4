import itertools

import numpy as np

from pilot.expert.guide import (
    ClearanceMap,
    GuideFollower,
    curvature_bounded_path,
    grid_path,
    pursuit_flight,
)
from pilot.geometry.polytope import inner_polytope
from pilot.world import Arena, Cylinder, make_arena
from pilot.world.arenas import LAYOUTS
from pilot.world.layout import wall as wall_with_openings


def test_guide_threads_the_narrow_gap_openings():
    for seed in range(3):
        arena = make_arena("quadrotor", "narrow_gap", seed)
        path = grid_path(arena, arena.start, arena.goal, 3, 0.25, 0.4, 1.0, margin=0.5)
        assert len(path) > 2
        dense = np.concatenate([np.linspace(a, b, 10) for a, b in itertools.pairwise(path)])
        assert arena.sdf(dense).min() >= 0.3  # clear of every wall, through the openings
        assert np.all(dense[:, 2] >= 0.5) and np.all(dense[:, 2] <= 3.0)


def test_a_doorway_narrower_than_the_clearance_is_found_at_a_narrower_one():
    """A wall across the arena with a 0.7 m doorway: at 0.4 m clearance no grid path exists
    (the straight segment through the wall comes back); with narrower clearances to try,
    the path goes through the door and keeps the narrower clearance."""
    lay = LAYOUTS["quadrotor"]
    wall = wall_with_openings(10.0, [(2.0, 1.1, 0.7, 2.2)], lay)
    arena = Arena("quadrotor", "door", 0, [0, 0, 1.5], [20, 0, 1.5], lay.bounds, wall)
    blocked = grid_path(arena, arena.start, arena.goal, 3, 0.25, 0.4, 1.0, margin=0.5)
    assert len(blocked) == 2 and arena.sdf(np.array([[10.0, 0.0, 1.5]]))[0] < 0
    path = grid_path(arena, arena.start, arena.goal, 3, 0.25, 0.4, 1.0, margin=0.5,
                     narrower=(0.3, 0.2))
    dense = np.concatenate([np.linspace(a, b, 20) for a, b in itertools.pairwise(path)])
    assert len(path) > 2 and arena.sdf(dense).min() >= 0.2 - 0.125  # a cell's half-width
    crossing = dense[np.argmin(np.abs(dense[:, 0] - 10.0))]
    assert abs(crossing[1] - 2.0) < 0.35 and crossing[2] < 2.2  # through the door


def test_forward_only_guide_never_turns_back():
    arena = make_arena("fixedwing", "moderate", 0)
    path = grid_path(arena, arena.start, arena.goal, 2, 1.0, 1.0, 6.0, plane_z=10.0,
                     forward_only=True)
    assert len(path) > 2 and np.all(np.diff(path[:, 0]) > 0)


def test_follower_progress_is_monotone_and_the_local_goal_leads():
    follower = GuideFollower(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]), 3.0)
    np.testing.assert_allclose(follower.local_goal(np.array([1.0, 0.5])), [4.0, 0.0])
    # progress moves at most 5 m a call (no shortcuts across the path) ...
    np.testing.assert_allclose(follower.local_goal(np.array([9.0, 0.0])), [4.0, 0.0])
    np.testing.assert_allclose(follower.local_goal(np.array([5.0, 0.0])), [8.0, 0.0])
    np.testing.assert_allclose(follower.local_goal(np.array([9.5, 0.0])), [10.0, 2.5])
    # ... and never back
    np.testing.assert_allclose(follower.local_goal(np.array([0.0, 0.0])), [10.0, 3.0])
    np.testing.assert_allclose(follower.local_goal(np.array([10.0, 4.5])), [10.0, 7.5])
    np.testing.assert_allclose(follower.local_goal(np.array([10.0, 9.5])), [10.0, 10.0])


def test_inner_polytopes_lie_inside_the_ball_and_touch_it():
    rng = np.random.default_rng(0)
    for dim in (2, 3):
        normals, bounds = inner_polytope(dim, 8)
        # sample the polytope's boundary along random rays: never outside the unit ball
        directions = rng.normal(size=(5000, dim))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        radius = np.min(bounds[None] / np.maximum(directions @ normals.T, 1e-12), axis=1)
        assert radius.max() <= 1.0 + 1e-9 and radius.max() > 0.97


def _turning(path: np.ndarray) -> np.ndarray:
    """Heading change (rad) between consecutive chords of a polyline."""
    heading = np.unwrap(np.arctan2(*np.diff(path, axis=0).T[::-1]))
    return np.abs(np.diff(heading))


def test_curvature_guide_is_flyable_and_keeps_its_clearance():
    radius, sample = 7.5, 0.5
    for seed in range(3):
        arena = make_arena("fixedwing", "dense", seed)
        cmap = ClearanceMap(arena, 10.0, 0.5, margin=2.3)
        heading = float(np.arctan2(*(arena.goal[1::-1] - arena.start[1::-1])))
        path = curvature_bounded_path(cmap, arena.start[:2], heading, arena.goal[:2],
                                      turn_radius=radius, min_clearance=1.5, preferred=4.0,
                                      pursuit_speed=9.0, flight_clearance=2.0, greed=1.5)
        assert path is not None
        np.testing.assert_allclose(path[0], arena.start[:2])
        np.testing.assert_allclose(path[-1], arena.goal[:2])
        body = path[1:-1]  # the arcs' samples, every 0.5 m (the last joins the goal)
        np.testing.assert_allclose(np.linalg.norm(np.diff(body, axis=0), axis=1), sample,
                                   atol=0.02)
        # curvature ≤ 1/R: at most sample/R of heading change between 0.5 m chords
        assert _turning(body).max() <= sample / radius + 1e-6
        # and the path starts along the initial heading
        first = body[0] - path[0]
        assert abs(np.arctan2(first[1], first[0]) - heading) <= sample / radius
        exact = arena.sdf(np.column_stack([body, np.full(len(body), 10.0)]))
        assert exact.min() >= 1.5 - 0.05  # bilinear reading of the exact SDF
        lo, hi = arena.bounds.lo[:2] + 2.3, arena.bounds.hi[:2] - 2.3
        assert np.all((body >= lo - 1e-9) & (body <= hi + 1e-9))
        # an independent L1 simulation (projection onto the path, not the search's own
        # model) flies it clear of every obstacle by more than the 0.5 m vehicle radius
        flight = pursuit_flight(path, heading, 9.0)
        assert np.linalg.norm(flight[-1] - path[-1]) <= 3.0
        assert arena.sdf(np.column_stack([flight, np.full(len(flight), 10.0)])).min() > 1.0


def test_curvature_guide_reports_a_blocked_arena():
    lay = LAYOUTS["fixedwing"]
    wall = [Cylinder((50.0, y, 15.0), (0, 0, 1), 3.0, 30.0) for y in range(-40, 41, 4)]
    arena = Arena("fixedwing", "hand", 0, [0, 0, 10], [100, 0, 10], lay.bounds, wall)
    cmap = ClearanceMap(arena, 10.0, 0.5, margin=2.3)
    assert curvature_bounded_path(cmap, arena.start[:2], 0.0, arena.goal[:2], turn_radius=7.5,
                                  min_clearance=1.0, preferred=4.0, pursuit_speed=9.0,
                                  flight_clearance=1.0, max_expansions=5000) is None


def test_pursuit_flight_tracks_a_circle_exactly():
    # on a circle L1 guidance is exact: a_lat = V²/R with the target a chord ahead
    theta = np.linspace(0.0, 1.5 * np.pi, 600)
    circle = 20.0 * np.column_stack([np.sin(theta), 1.0 - np.cos(theta)])
    flight = pursuit_flight(circle, 0.0, 9.0)
    radius = np.linalg.norm(flight - [0.0, 20.0], axis=1)
    assert np.abs(radius - 20.0).max() < 0.1


def test_follower_extends_past_the_end_only_when_asked():
    points = np.array([[0.0, 0.0], [10.0, 0.0]])
    np.testing.assert_allclose(GuideFollower(points, 3.0).ahead(np.array([12.0])), [[10.0, 0]])
    np.testing.assert_allclose(GuideFollower(points, 3.0, extend=True).ahead(np.array([12.0])),
                               [[12.0, 0.0]])
