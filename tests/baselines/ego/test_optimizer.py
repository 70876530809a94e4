"""EGO's cost terms against finite differences (every piecewise branch), and a rebound case:
a straight initial spline through a cylinder ends collision-free."""

from __future__ import annotations

import numpy as np
import pytest

from pilot.baselines.ego import bspline
from pilot.baselines.ego.optimizer import (
    ControlPoints,
    ReboundOptimizer,
    collision_cost,
    feasibility_cost,
    fitness_cost,
    smoothness_cost,
)
from pilot.mapping import CameraModel, VoxelMap
from pilot.mapping.voxel import _inflate

RNG = np.random.default_rng(3)
Q = np.cumsum(RNG.normal(0.35, 0.15, (14, 3)), axis=0)
DT = 0.16


def numeric_gradient(cost, q, h=1e-6):
    grad = np.zeros_like(q)
    for idx in np.ndindex(q.shape):
        plus, minus = q.copy(), q.copy()
        plus[idx] += h
        minus[idx] -= h
        grad[idx] = (cost(plus) - cost(minus)) / (2 * h)
    return grad


def check(cost_and_grad, q, atol=1e-5):
    _, grad = cost_and_grad(q)
    np.testing.assert_allclose(grad, numeric_gradient(lambda x: cost_and_grad(x)[0], q),
                               atol=atol, rtol=1e-5)


def test_smoothness_gradient():
    check(smoothness_cost, Q)


@pytest.mark.parametrize("offset", [-0.7, -0.3, 0.2, 1.4])  # c ≤ 0, 0 < c < s_f, c ≥ s_f
def test_collision_gradient_in_every_branch(offset):
    owner = np.array([4, 5, 5, 9], dtype=np.int64)
    direction = RNG.normal(size=(4, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    base = Q[owner] + offset * direction  # (Q − p)·v = −offset → c = 0.5 + offset
    cost, _ = collision_cost(Q, owner, base, direction, 0.5)
    assert (cost == 0) == (offset < -0.5)  # c = s_f + offset
    check(lambda q: collision_cost(q, owner, base, direction, 0.5), Q)


def test_collision_cost_is_continuous_at_the_surface():
    owner, direction = np.array([5], dtype=np.int64), np.array([[1.0, 0, 0]])
    values = [collision_cost(Q, owner, Q[owner] + np.array([[d, 0, 0]]), direction, 0.5)[0]
              for d in (-1e-9, 1e-9)]
    assert np.isclose(values[0], values[1], atol=1e-7) and np.isclose(values[0], 0.125)


def test_feasibility_gradient_above_and_below_both_limits():
    fast = Q * 3.0  # velocities and accelerations beyond the limits, both signs
    fast[::2, 1] *= -1
    cost, _ = feasibility_cost(fast, DT, 2.0, 3.0)
    assert cost > 0
    check(lambda q: feasibility_cost(q, DT, 2.0, 3.0), fast, atol=1e-3)
    assert feasibility_cost(Q * 1e-3, DT, 2.0, 3.0)[0] == 0.0


def test_fitness_gradient():
    reference = Q[1:-1] + RNG.normal(0, 0.1, (len(Q) - 2, 3))
    check(lambda q: fitness_cost(q, reference), Q)


def cylinder_map(x: float, y: float, radius: float) -> VoxelMap:
    grid = VoxelMap(np.array([-2.0, -8.0, 0.5]), np.array([22.0, 8.0, 3.0]),
                    CameraModel(56.0, 56.6, 55.5, 31.5, 64, 112))
    idx = np.stack(np.meshgrid(*[np.arange(d) for d in grid.dims], indexing="ij"), -1)
    centres = grid.lo + (idx + 0.5) * grid.resolution
    grid.log_odds[np.hypot(centres[..., 0] - x, centres[..., 1] - y) < radius] = 2.0
    whole = np.array([[0, 0, 0], grid.dims - 1])
    _inflate(grid.log_odds, grid.inflated, whole, whole, np.array([1, 1, 1]), grid.log_occ, -1)
    return grid


def test_a_straight_spline_through_a_cylinder_rebounds_clear_of_it():
    grid = cylinder_map(5.0, 0.05, 0.3)
    ts = 0.4 / 3.0 * 1.2
    samples = np.stack([np.linspace(1, 9, 30), np.zeros(30), np.full(30, 1.5)], 1)
    derivatives = np.array([[3.0, 0, 0], [3.0, 0, 0], [0, 0, 0], [0, 0, 0]])
    cps = ControlPoints(bspline.parameterize(ts, samples, derivatives))
    before = bspline.evaluate(cps.points, ts, np.linspace(0, bspline.duration(cps.points, ts),
                                                          400))
    assert (np.hypot(before[:, 0] - 5, before[:, 1] - 0.05) < 0.3).any()
    optimizer = ReboundOptimizer(grid, 3.0, 4.0)
    assert len(optimizer.init_control_points(cps)) == 1 and cps.pairs > 0
    assert optimizer.rebound_optimize(cps, ts)
    after = bspline.evaluate(cps.points, ts, np.linspace(0, bspline.duration(cps.points, ts),
                                                         400))
    assert (np.hypot(after[:, 0] - 5, after[:, 1] - 0.05) - 0.3).min() >= 0.3
    np.testing.assert_allclose(after[0], before[0], atol=1e-12)  # the fixed start
