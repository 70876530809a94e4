"""EGO's A* on a voxel grid: free space, a detour, and an unreachable end within the cap."""

from __future__ import annotations

import numpy as np

from pilot.baselines.ego.astar import AStar

LO, RES = np.array([-2.0, -8.0, 0.5]), 0.1


def empty() -> np.ndarray:
    return np.zeros((240, 160, 25), dtype=np.uint8)


def occupied(grid: np.ndarray, path: np.ndarray) -> np.ndarray:
    idx = np.floor((path - LO) / RES).astype(int)
    return grid[idx[:, 0], idx[:, 1], idx[:, 2]].astype(bool)


def test_free_space_gives_the_straight_line():
    path = AStar().search(empty(), LO, RES, np.array([1.0, 0, 1.5]), np.array([3.0, 0, 1.5]))
    assert path is not None
    np.testing.assert_allclose(path[0], [1.0, 0, 1.5], atol=0.051)
    np.testing.assert_allclose(path[-1], [3.0, 0, 1.5], atol=0.051)
    assert np.abs(path[:, 1:] - [0, 1.5]).max() < 0.051 and len(path) == 21


def test_a_box_is_detoured_at_near_optimal_length():
    grid = empty()
    grid[38:42, 70:90, :] = 1  # x ∈ [1.8, 2.2], y ∈ [-1, 1], full height
    search = AStar()
    path = search.search(grid, LO, RES, np.array([1.0, 0, 1.5]), np.array([3.0, 0, 1.5]))
    assert path is not None and not occupied(grid, path).any()
    length = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
    assert 2.0 * np.hypot(1.0, 1.0) - 0.1 < length < 3.6


def test_an_enclosed_end_fails_within_the_expansion_cap():
    grid = empty()
    grid[48:53, 78:83, 8:13] = 1
    grid[49:52, 79:82, 9:12] = 0  # a hollow cell around the end
    search = AStar(max_expansions=5_000)
    end = LO + (np.array([50, 80, 10]) + 0.5) * RES
    assert search.search(grid, LO, RES, np.array([1.0, 0, 1.5]), end) is None
    assert search.last_expansions <= 5_001
