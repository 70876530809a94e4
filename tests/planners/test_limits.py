"""The projection of a plan into the dynamic limits: properties and cross-checks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pilot.errors import ConfigError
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


BOX = (np.array([-20.0, -8.0, 0.65]), np.array([20.0, 8.0, 2.85]))  # a flight band, less r


def in_box(points: np.ndarray, box, tol: float) -> bool:
    return bool(np.all(points >= box[0] - tol) and np.all(points <= box[1] + tol))


@pytest.mark.parametrize("seed", range(6))
def test_the_geofence_keeps_a_plan_that_dives_through_the_floor_inside_the_box(seed):
    rng = np.random.default_rng(seed)
    projection = DynamicProjection(BASIS, V_MAX, A_MAX, BOX)
    position = np.array([rng.uniform(-5, 5), rng.uniform(-2, 2), 1.2])
    velocity = np.array([2.0, 0.0, -0.5])
    times = (np.arange(3)[:, None] + np.arange(6)[None] / 5) * 0.5
    dive = position + times[..., None] * np.array([2.0, 0.0, -1.5])  # z 1.2 → −1.05 m
    projected = projection.project(dive + rng.normal(0, 0.05, BASIS.shape), position,
                                   velocity, np.zeros(3))
    assert projected is not None and projection.outside == 0
    assert not in_box(dive, BOX, 0.0)
    # all but the start state's 3, within OSQP's tolerance (1e-3 relative to rows of ~20 m)
    assert in_box(projected.reshape(-1, 3)[3:], BOX, 2e-2)
    assert inside(projection, projected - position, tol=2e-2)
    plan = PiecewiseBezier(projected, BASIS.segment_duration)
    heights = plan.position(np.linspace(0.0, BASIS.horizon, 301))[:, 2]
    assert heights.min() >= BOX[0][2] - 2e-2  # the whole curve, by the convex hull


def test_a_box_that_never_binds_changes_nothing():
    rng = np.random.default_rng(4)
    plain = DynamicProjection(BASIS, V_MAX, A_MAX)
    fenced = DynamicProjection(BASIS, V_MAX, A_MAX, (np.full(3, -1e3), np.full(3, 1e3)))
    for _ in range(4):
        position = rng.uniform(-5, 5, 3)
        velocity, acceleration = rng.normal(0, 1.5, 3), rng.normal(0, 2.0, 3)
        wild = position + rng.normal(0, 3.0, BASIS.shape)
        np.testing.assert_allclose(fenced.project(wild, position, velocity, acceleration),
                                   plain.project(wild, position, velocity, acceleration),
                                   atol=1e-2)  # OSQP's tolerance, 1e-3, on other iterates
    assert (fenced.closed_form, fenced.solved) == (plain.closed_form, plain.solved)


def test_a_box_the_limits_cannot_keep_brakes_within_them_and_is_counted():
    """At the floor, falling at the vertical speed limit: no plan within the limits stays
    above it, so the soft box brakes as hard as they allow."""
    projection = DynamicProjection(BASIS, V_MAX, A_MAX, BOX)
    position, velocity = np.array([0.0, 0.0, 0.7]), np.array([0.0, 0.0, -1.0])
    times = (np.arange(3)[:, None] + np.arange(6)[None] / 5) * 0.5
    falling = position + times[..., None] * velocity
    projected = projection.project(falling, position, velocity, np.zeros(3))
    assert projected is not None and projection.outside == 1
    assert inside(projection, projected - position, tol=2e-2)  # the limits still hold
    plan = PiecewiseBezier(projected, BASIS.segment_duration)
    times = np.linspace(0.0, BASIS.horizon, 301)
    vertical = plan.velocity(times)[:, 2]
    assert vertical[-1] > -0.05  # it stops falling within the horizon: full braking
    # the control points' vertical acceleration bound is 1.4 m/s² (ζ = 0.35) and the first
    # 3 are fixed by the start state, so it bottoms out ≈ 0.48 m lower (0.22 m); without the
    # box the projection keeps the network's fall (to −0.8 m)
    unfenced = DynamicProjection(BASIS, V_MAX, A_MAX).project(falling, position, velocity,
                                                             np.zeros(3))
    assert unfenced[..., 2].min() < -0.7
    assert plan.position(times)[:, 2].min() > 0.7 - 0.5


#: the generalist shipped until 2026-12-22, kept with its weights by the lab
#: (lab/candidates/README.md): a student that leaves the Cube arena through its floor
PREVIOUS = str(Path(__file__).resolve().parents[2] / "lab" / "candidates" /
               "pilot-varied-r2" / "pilot-quadrotor-cpu.onnx")


def test_the_geofence_keeps_a_student_inside_the_flight_band():
    """A validation trial (seed 5011, not an evaluation seed) in which the generalist shipped
    before leaves the Cube arena through the floor it cannot see."""
    arena = make_arena("quadrotor", "cube", 5011)
    plain = run_episode(make("pilot", checkpoint=PREVIOUS, guard=False), arena, 5011)
    fenced = run_episode(make("pilot", checkpoint=PREVIOUS, geofence=True, guard=False),
                         arena, 5011)
    assert plain.outcome == "out_of_bounds" and plain.position[:, 2].min() < arena.bounds.z[0]
    assert fenced.outcome == "success"
    assert fenced.position[:, 2].min() > arena.bounds.z[0]


def test_the_geofence_is_a_row_of_the_projection():
    with pytest.raises(ConfigError, match="geofence=true needs limits=true"):
        make("pilot", geofence=True, limits=False)
