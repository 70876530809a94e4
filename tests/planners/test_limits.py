"""The projection of a plan into the dynamic limits: properties and cross-checks."""

from __future__ import annotations

import numpy as np
import pytest

from pilot.geometry.bezier import BezierBasis, PiecewiseBezier
from pilot.planners import make
from pilot.planners.limits import DynamicProjection
from pilot.sim.episode import run_episode
from pilot.world import make_arena

BASIS = BezierBasis(5, 3, 0.5, 3)
V_MAX, A_MAX = 3.0, 4.0


def inside(projection: DynamicProjection, points: np.ndarray, tol: float) -> bool:
    """Every velocity and acceleration control point inside its polytope."""
    u = points.reshape(-1)
    ok = True
    for order, bound in ((1, projection.velocity_bound), (2, projection.acceleration_bound)):
        d = (BASIS.derivative_map(order) @ u).reshape(-1, 3)
        ok &= bool(np.all(d @ projection.normals.T <= bound + tol))
    return ok


@pytest.mark.parametrize("seed", range(8))
def test_a_wild_plan_is_brought_inside_the_polytopes_from_its_start_state(seed):
    rng = np.random.default_rng(seed)
    projection = DynamicProjection(BASIS, V_MAX, A_MAX)
    position = rng.uniform(-5, 5, 3)
    velocity, acceleration = rng.normal(0, 1.5, 3), rng.normal(0, 2.0, 3)
    wild = position + rng.normal(0, 3.0, BASIS.shape)  # far outside the limits
    projected = projection.project(wild, position, velocity, acceleration)
    assert projected is not None
    assert inside(projection, projected - position, tol=2e-2)
    v0, a0 = projection.start_state(velocity, acceleration)
    plan = PiecewiseBezier(projected, BASIS.segment_duration)
    np.testing.assert_allclose(plan.position(0.0), position, atol=1e-3)
    np.testing.assert_allclose(plan.velocity(0.0), v0, atol=1e-2)
    np.testing.assert_allclose(plan.acceleration(0.0), a0, atol=5e-2)
    # C² at the joints, so the flown reference has no jump
    for t in (0.5, 1.0):
        for order in range(3):
            np.testing.assert_allclose(plan.derivative(t - 1e-9, order),
                                       plan.derivative(t + 1e-9, order), atol=5e-2)
    # by the convex-hull property the whole curve keeps within the balls' radii
    times = np.linspace(0.0, BASIS.horizon, 301)
    assert np.linalg.norm(plan.velocity(times), axis=1).max() <= V_MAX + 0.05
    assert np.linalg.norm(plan.acceleration(times), axis=1).max() <= A_MAX + 0.05


def test_a_plan_that_already_complies_comes_back_unchanged():
    projection = DynamicProjection(BASIS, V_MAX, A_MAX)
    times = (np.arange(3)[:, None] + np.arange(6)[None] / 5) * 0.5
    position, velocity = np.array([1.0, 2.0, 1.5]), np.array([1.0, 0.5, 0.0])
    line = position + times[..., None] * velocity  # constant velocity, inside
    np.testing.assert_allclose(projection.project(line, position, velocity, np.zeros(3)),
                               line, atol=1e-9)
    assert projection.closed_form == 1 and projection.solved == 0


def test_the_closed_form_and_osqp_agree_where_both_apply():
    """Where the equality-constrained solution is inside, OSQP finds it too."""
    rng = np.random.default_rng(3)
    projection = DynamicProjection(BASIS, V_MAX, A_MAX)
    position, velocity = np.zeros(3), np.array([1.0, 0.0, 0.0])
    times = (np.arange(3)[:, None] + np.arange(6)[None] / 5) * 0.5
    near = position + times[..., None] * velocity + rng.normal(0, 1e-3, BASIS.shape)
    closed = projection.project(near, position, velocity, np.zeros(3))
    assert projection.closed_form == 1
    c = np.zeros(27)
    c[3:6] = velocity
    qp = projection.solve_qp((near - position).reshape(-1), c)
    np.testing.assert_allclose(qp.reshape(BASIS.shape) + position, closed, atol=2e-3)


def test_the_student_flies_within_the_acceleration_limit_with_the_projection():
    arena = make_arena("quadrotor", "dense", 1004)  # a trial that exceeded 4 m/s² without
    raw = run_episode(make("pilot-paper", limits=False), arena, 1004)
    limited = run_episode(make("pilot-paper"), arena, 1004)
    assert raw.over_acceleration_share > 0.05
    assert limited.over_acceleration_share < 0.01
    assert limited.fallbacks == 0


def test_the_state_of_a_plan_at_a_time_matches_its_curve():
    rng = np.random.default_rng(5)
    projection = DynamicProjection(BASIS, V_MAX, A_MAX)
    points = rng.normal(0, 1.0, BASIS.shape)
    curve = PiecewiseBezier(points, BASIS.segment_duration)
    for t in (0.1, 0.1, 0.73):  # cached, then another time
        v, a = projection.state_at(points, t)
        np.testing.assert_allclose(v, np.atleast_2d(curve.velocity(t))[0], atol=1e-9)
        np.testing.assert_allclose(a, np.atleast_2d(curve.acceleration(t))[0], atol=1e-9)
