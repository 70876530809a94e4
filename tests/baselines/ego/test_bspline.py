"""B-spline ↔ Bézier exactness, parameterisation round trips, EGO's feasibility ratio and
time re-allocation, and the re-timing into the harness's Plan."""

from __future__ import annotations

import numpy as np

from pilot.baselines.ego import bspline
from pilot.baselines.ego.planner import _retime_maps
from pilot.geometry.bezier import BezierBasis, PiecewiseBezier, de_casteljau

RNG = np.random.default_rng(7)
POINTS = np.cumsum(RNG.normal(0.4, 0.2, (12, 3)), axis=0)
DT = 0.16


def test_the_matrix_form_and_the_bezier_pieces_equal_de_boor():
    knots = bspline.uniform_knots(len(POINTS), DT)
    pieces = bspline.to_bezier(POINTS)
    times = np.linspace(0, bspline.duration(POINTS, DT), 97)
    fast = bspline.evaluate(POINTS, DT, times)
    for t, p in zip(times, fast, strict=True):
        reference = bspline.de_boor(knots, POINTS, t)
        k = min(int(t / DT), len(POINTS) - 4)
        bezier = de_casteljau(pieces[k], t / DT - k)
        np.testing.assert_allclose(p, reference, atol=1e-12)
        np.testing.assert_allclose(bezier, reference, atol=1e-12)


def test_derivatives_match_finite_differences():
    times, h = np.linspace(0.05, bspline.duration(POINTS, DT) - 0.05, 31), 1e-6
    for order in (1, 2):
        analytic = bspline.evaluate(POINTS, DT, times, order)
        numeric = (bspline.evaluate(POINTS, DT, times + h, order - 1)
                   - bspline.evaluate(POINTS, DT, times - h, order - 1)) / (2 * h)
        np.testing.assert_allclose(analytic, numeric, atol=1e-4 * order)


def test_parameterize_recovers_a_spline_from_its_knot_points_and_end_derivatives():
    knots_t = np.arange(len(POINTS) - 2) * DT
    samples = bspline.evaluate(POINTS, DT, knots_t)
    end = knots_t[-1]
    derivatives = np.array([bspline.evaluate(POINTS, DT, [0.0], 1)[0],
                            bspline.evaluate(POINTS, DT, [end], 1)[0],
                            bspline.evaluate(POINTS, DT, [0.0], 2)[0],
                            bspline.evaluate(POINTS, DT, [end], 2)[0]])
    np.testing.assert_allclose(bspline.parameterize(DT, samples, derivatives), POINTS,
                               atol=1e-9)


def test_feasibility_and_time_reallocation():
    feasible, ratio = bspline.feasibility(POINTS, DT, 10.0, 100.0)
    assert feasible
    v_peak = np.abs(np.diff(POINTS, axis=0) / DT).max()
    feasible, ratio = bspline.feasibility(POINTS, DT, v_peak / 2, 1e3)
    assert not feasible and np.isclose(ratio, 2.0)
    knots = bspline.lengthen_knots(len(POINTS), DT, 1.5)
    uniform = bspline.uniform_knots(len(POINTS), DT)
    np.testing.assert_array_equal(knots[:6], uniform[:6])  # the start's timing is kept
    assert np.isclose(knots[-6] - knots[5], 1.5 * (uniform[-6] - uniform[5]))
    derivatives = np.zeros((4, 3))
    stretched, new_dt, samples = bspline.reparameterize(POINTS, DT, 1.5, derivatives)
    assert len(stretched) == len(POINTS) and new_dt > DT
    assert np.isclose(bspline.duration(stretched, new_dt), knots[len(POINTS)] - knots[3])
    np.testing.assert_allclose(samples[0], bspline.evaluate(POINTS, DT, [0.0])[0], atol=1e-12)


def test_retiming_pins_the_state_and_follows_the_spline():
    # a spline as EGO makes them: 3 m/s, ~1 m/s² of turning, knots every 0.16 s
    t = np.arange(16) * DT
    path = np.stack([3 * t, np.sin(t), 1.5 + 0.3 * np.cos(2 * t)], 1)
    velocity = np.stack([np.full_like(t, 3.0), np.cos(t), -0.6 * np.sin(2 * t)], 1)
    acceleration = np.stack([0 * t, -np.sin(t), -1.2 * np.cos(2 * t)], 1)
    points = bspline.parameterize(DT, path, np.array([velocity[0], velocity[-1],
                                                      acceleration[0], acceleration[-1]]))
    basis = BezierBasis()
    pin, fit, times = _retime_maps(basis)
    t_cur = 0.37  # between knots
    state = np.stack([bspline.evaluate(points, DT, [t_cur], d)[0] for d in range(3)])
    fitted = pin @ state + fit @ bspline.evaluate(points, DT, t_cur + times)
    plan = PiecewiseBezier(fitted.reshape(basis.shape), basis.segment_duration)
    for order in range(3):
        np.testing.assert_allclose(plan.derivative(np.array([0.0]), order)[0], state[order],
                                   atol=1e-9)
    check = np.linspace(0, 1.1, 56)
    position_error = plan.position(check) - bspline.evaluate(points, DT, t_cur + check)
    velocity_error = plan.velocity(check) - bspline.evaluate(points, DT, t_cur + check, 1)
    assert np.abs(position_error).max() < 2e-3
    assert np.abs(velocity_error).max() < 2e-2
