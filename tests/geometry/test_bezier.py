import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.optimize import nnls

from pilot.geometry.bezier import (
    BezierBasis,
    PiecewiseBezier,
    bernstein,
    de_casteljau,
    difference_matrix,
)


def random_curve(rng, degree=5, segments=3, dim=3, duration=0.5):
    return PiecewiseBezier(rng.normal(size=(segments, degree + 1, dim)), duration)


def c2_curve(rng, basis: BezierBasis, p0, v0, a0) -> np.ndarray:
    """Stacked control points of a random C² curve from (p0, v0, a0): random points
    projected onto the affine set A_c U = c."""
    a_c, c = basis.continuity_map(p0, v0, a0)
    u = rng.normal(size=basis.num_variables)
    return u + np.linalg.lstsq(a_c, c - a_c @ u, rcond=None)[0]


def test_bernstein_is_a_partition_of_unity():
    s = np.linspace(0, 1, 11)
    for degree in range(8):
        b = bernstein(degree, s)
        assert b.shape == (11, degree + 1)
        np.testing.assert_allclose(b.sum(axis=1), 1.0, atol=1e-14)
        assert np.all(b >= 0)


@pytest.mark.parametrize("degree", [2, 3, 5, 7])
def test_bernstein_equals_de_casteljau(degree):
    rng = np.random.default_rng(degree)
    points = rng.normal(size=(degree + 1, 3))
    for s in np.linspace(0, 1, 13):
        np.testing.assert_allclose(bernstein(degree, [s])[0] @ points, de_casteljau(points, s),
                                   atol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivatives_match_finite_differences(order):
    rng = np.random.default_rng(order)
    curve = random_curve(rng)
    t = np.linspace(0.02, curve.horizon - 0.02, 37)
    t = t[np.abs((t / 0.5) - np.round(t / 0.5)) > 0.02]  # stay off the junctions
    h = 1e-5
    fd = (curve.derivative(t + h, order - 1) - curve.derivative(t - h, order - 1)) / (2 * h)
    np.testing.assert_allclose(curve.derivative(t, order), fd, rtol=1e-5, atol=1e-4)


def test_named_derivatives_and_scalar_times():
    curve = random_curve(np.random.default_rng(0))
    for order, fn in enumerate((curve.position, curve.velocity, curve.acceleration, curve.jerk)):
        np.testing.assert_array_equal(fn([0.3]), curve.derivative([0.3], order))
        np.testing.assert_array_equal(fn(0.3), curve.derivative([0.3], order)[0])


def test_degree_five_has_zero_sixth_derivative():
    curve = random_curve(np.random.default_rng(1))
    np.testing.assert_array_equal(curve.derivative([0.1, 0.7], 6), 0.0)


def test_times_beyond_horizon_clamp_to_the_end():
    curve = random_curve(np.random.default_rng(2))
    np.testing.assert_array_equal(curve.position([5.0, -1.0]),
                                  curve.position([curve.horizon, 0.0]))
    np.testing.assert_allclose(curve.position(curve.horizon), curve.control_points[-1, -1])
    np.testing.assert_allclose(curve.position(0.0), curve.control_points[0, 0])


@pytest.mark.parametrize("order", [0, 1, 2])
def test_sampling_matrix_equals_evaluation(order):
    rng = np.random.default_rng(3)
    curve = random_curve(rng, dim=2)
    times = np.linspace(0.1, 1.5, 15)  # H = 15 samples every 0.1 s
    sampled = curve.basis.sampling_matrix(times, order) @ curve.stacked
    np.testing.assert_allclose(sampled.reshape(15, 2), curve.derivative(times, order),
                               atol=1e-12)


def test_derivative_map_gives_the_hodograph_control_points():
    """Each segment's velocity is the Bézier curve of degree m-1 whose control points are
    A_d U (eq. 11): evaluate those points by de Casteljau and compare."""
    rng = np.random.default_rng(4)
    curve = random_curve(rng)
    b = curve.basis
    for order in (1, 2):
        points = (b.derivative_map(order) @ curve.stacked).reshape(b.num_segments,
                                                                    b.degree + 1 - order, 3)
        for j in range(b.num_segments):
            for s in (0.0, 0.3, 1.0):
                t = min((j + s) * b.segment_duration, b.horizon)
                if s == 1.0 and j < b.num_segments - 1:
                    continue  # the junction belongs to the next segment
                np.testing.assert_allclose(de_casteljau(points[j], s),
                                           curve.derivative(t, order), atol=1e-10)


def in_convex_hull(point: np.ndarray, vertices: np.ndarray) -> bool:
    """Whether ``point`` is within 1e-7 of the coordinates' scale of the hull: the nearest
    convex combination Σ λ_i v_i (λ ≥ 0, Σ λ = 1, the sum held by a heavily weighted row) by
    non-negative least squares, which a flat hull (collinear control points, where the
    curve's value is off the hull by rounding only) does not trouble as an LP does."""
    scale = 1.0 + np.abs(vertices).max() + np.abs(point).max()
    weight = 1e3 * scale
    a = np.vstack([vertices.T, np.full(len(vertices), weight)])
    lam, _ = nnls(a, np.append(point, weight))
    return bool(np.abs(vertices.T @ lam - point).max() <= 1e-7 * scale
                and abs(lam.sum() - 1.0) <= 1e-7)


@settings(max_examples=40, deadline=None)
@given(
    points=arrays(np.float64, (2, 6, 3), elements=st.floats(-10, 10, allow_nan=False)),
    t=st.floats(0.0, 1.0),
    order=st.sampled_from([0, 1, 2]),
)
@example(points=np.array([[[-1.0, 3, 3]] + [[3.0, 3, 3]] * 5, [[3.0, 3, 3]] * 6]), t=1e-9,
         order=0)  # flat hulls: the curve's value off them by rounding only
@example(points=np.array([[[0.0, -6, 6]] + [[6.0, 6, 6]] * 5, [[6.0, 6, 6]] * 6]), t=1e-9,
         order=0)
def test_convex_hull_property(points, t, order):
    """The curve and its derivatives lie in the hull of their segment's (difference)
    control points — what lets the expert bound v and a by bounding A_d U."""
    curve = PiecewiseBezier(points, 0.5)
    b = curve.basis
    segment = min(int(t // 0.5), 1)
    hull = (b.derivative_map(order) @ curve.stacked).reshape(2, 6 - order, 3)[segment]
    value = curve.derivative(t, order)
    assert in_convex_hull(value, hull)
    outside = hull.mean(axis=0) + 2.0 * (hull.max(axis=0) - hull.min(axis=0)) + 1.0
    assert not in_convex_hull(outside, hull)  # the check can fail


def test_c2_curve_satisfies_continuity_and_perturbed_does_not():
    rng = np.random.default_rng(5)
    basis = BezierBasis(5, 3, 0.5, 3)
    p0, v0, a0 = rng.normal(size=(3, 3))
    u = c2_curve(rng, basis, p0, v0, a0)
    a_c, c = basis.continuity_map(p0, v0, a0)
    assert np.max(np.abs(a_c @ u - c)) < 1e-9
    # the constraint means what it says: the state at t = 0 and smooth junctions
    curve = PiecewiseBezier(u.reshape(basis.shape), 0.5)
    np.testing.assert_allclose(curve.position(0.0), p0, atol=1e-9)
    np.testing.assert_allclose(curve.velocity(0.0), v0, atol=1e-9)
    np.testing.assert_allclose(curve.acceleration(0.0), a0, atol=1e-9)
    for junction in (0.5, 1.0):
        for order in range(3):
            left = curve.derivative(junction - 1e-9, order)
            np.testing.assert_allclose(left, curve.derivative(junction, order), atol=1e-5)
    for point in ((0, 0), (0, 5), (1, 0), (1, 4), (2, 2)):  # every one enters A_c
        bumped = u.copy()
        bumped[(point[0] * 6 + point[1]) * 3 + 1] += 1e-3
        assert np.max(np.abs(a_c @ bumped - c)) > 1e-6, point


def test_continuity_map_shape_rank_and_free_points():
    basis = BezierBasis(5, 3, 0.5, 3)
    a_c, _ = basis.continuity_map(np.zeros(3), np.zeros(3), np.zeros(3))
    assert a_c.shape == (27, 54)
    assert np.linalg.matrix_rank(a_c) == 27
    # initial state + C² junctions bind points 0..2 of each segment and 3..5 of all but the
    # last; the last segment's points 3..5 are free
    used = (np.abs(a_c).sum(axis=0) > 0).reshape(3, 6, 3)
    assert not used[2, 3:].any()
    assert used[:2].all() and used[2, :3].all()


def test_difference_matrix_is_the_paper_formula():
    m = 5
    np.testing.assert_array_equal(difference_matrix(m, 1)[0], [-5, 5, 0, 0, 0, 0])
    np.testing.assert_array_equal(difference_matrix(m, 2)[1], [0, 20, -40, 20, 0, 0])
    assert difference_matrix(m, 6).shape == (0, 6)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="control_points"):
        PiecewiseBezier(np.zeros((3, 6)), 0.5)
    with pytest.raises(ValueError, match="finite"):
        PiecewiseBezier(np.full((1, 6, 3), np.nan), 0.5)
    with pytest.raises(ValueError, match="segment_duration"):
        PiecewiseBezier(np.zeros((1, 6, 3)), 0.0)
    with pytest.raises(ValueError, match="finite"):
        random_curve(np.random.default_rng(0)).position([np.inf])
    with pytest.raises(ValueError, match="velocity0"):
        BezierBasis().continuity_map(np.zeros(3), np.zeros(2), np.zeros(3))
