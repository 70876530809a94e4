import itertools

import numpy as np

from pilot.expert.guide import GuideFollower, grid_path
from pilot.expert.polytope import inner_polytope
from pilot.world import make_arena


def test_guide_threads_the_narrow_gap_openings():
    for seed in range(3):
        arena = make_arena("quadrotor", "narrow_gap", seed)
        path = grid_path(arena, arena.start, arena.goal, 3, 0.25, 0.4, 1.0, margin=0.5)
        assert len(path) > 2
        dense = np.concatenate([np.linspace(a, b, 10) for a, b in itertools.pairwise(path)])
        assert arena.sdf(dense).min() >= 0.3  # clear of every wall, through the openings
        assert np.all(dense[:, 2] >= 0.5) and np.all(dense[:, 2] <= 3.0)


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
