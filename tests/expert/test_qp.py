"""The OSQP problem against an independent formulation of the same small QP (scipy SLSQP on
the paper's formulas, evaluated with the Bézier curve itself rather than the QP matrices)."""

import numpy as np
from scipy.optimize import minimize

from pilot.expert.qp import ExpertQP
from pilot.geometry.bezier import BezierBasis, PiecewiseBezier, difference_matrix
from pilot.geometry.polytope import inner_polytope

BASIS = BezierBasis(degree=3, num_segments=2, segment_duration=0.5, dim=2)
TIMES = np.array([0.25, 0.5, 0.75, 1.0])
WEIGHTS = (8.0, 0.4, 70.0, 50.0)
V_MAX, A_MAX = 2.0, 3.0


def problem():
    normals, bounds = inner_polytope(2, 8)
    qp = ExpertQP(BASIS, TIMES, 2, weights=WEIGHTS, velocity_normals=normals,
                  velocity_bound=V_MAX * bounds, acceleration_normals=normals,
                  acceleration_bound=A_MAX * bounds, min_speed=0.0, max_iter=200_000,
                  eps=1e-9)
    goal = np.array([3.0, 0.2])
    initial = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])  # p0 = 0, v0 = (0.5, 0), a0 = 0
    # one half-space per sample (slot 0): x + y ≤ -0.2 (then -0.34), as n·p ≥ b: more than
    # the initial velocity lets the curve meet, so the slack must take up the difference
    half_normals = np.zeros((4, 2, 2))
    half_normals[:, 0] = np.array([-1.0, -1.0]) / np.sqrt(2)
    offsets = np.full((4, 2), -np.inf)
    offsets[:, 0] = 0.2 / np.sqrt(2) + np.array([0.0, 0.0, 0.1, 0.1])
    lo, hi = np.array([-1.0, -0.5]), np.array([5.0, 0.5])
    qp.set_problem(goal, initial, half_normals, offsets, lo, hi)
    return qp, goal, initial, half_normals, offsets, lo, hi, normals, bounds


def independent_solution(goal, initial, half_normals, offsets, lo, hi, normals, bounds):
    m, M, n, T = BASIS.degree, BASIS.num_segments, BASIS.dim, BASIS.segment_duration
    nu = M * (m + 1) * n
    used = np.isfinite(offsets)

    def split(z):
        return z[:nu].reshape(M, m + 1, n), z[nu:].reshape(4, 2)

    def curve(z):
        return PiecewiseBezier(split(z)[0], T)

    def cost(z):
        c, sigma = curve(z), split(z)[1]
        return (WEIGHTS[0] * np.sum((c.position(TIMES) - goal) ** 2)
                + WEIGHTS[1] * np.sum(c.acceleration(TIMES) ** 2)
                + WEIGHTS[2] * sigma.sum() + WEIGHTS[3] * np.sum(sigma**2))

    def equalities(z):
        points = split(z)[0]
        segs = [PiecewiseBezier(points[j:j + 1], T) for j in range(M)]
        out = [segs[0].position(0.0) - initial[:2], segs[0].velocity(0.0) - initial[2:4],
               segs[0].acceleration(0.0) - initial[4:]]
        for order in range(3):  # C² at the junction, from the two segments separately
            out.append(segs[0].derivative(T, order) - segs[1].derivative(0.0, order))
        return np.concatenate(out)

    def inequalities(z):  # ≥ 0
        points, sigma = split(z)
        out = []
        for order, limit, skip in ((1, V_MAX, 2), (2, A_MAX, 1)):
            diff = difference_matrix(m, order) / T**order
            for j in range(M):
                cps = diff @ points[j]
                for i, cp in enumerate(cps):
                    if j == 0 and i < skip:
                        continue  # fixed by the initial state
                    out.append(limit * bounds - normals @ cp)
        flat = points.reshape(-1, n)
        for i, p in enumerate(flat):
            if i >= 3:
                out.extend([p - lo, hi - p])
        positions = curve(z).position(TIMES)
        for i in range(4):
            for k in range(2):
                if used[i, k]:
                    out.append([half_normals[i, k] @ positions[i] + sigma[i, k]
                                - offsets[i, k]])
        out.append(sigma.ravel())
        return np.concatenate([np.ravel(x) for x in out])

    z0 = np.zeros(nu + 8)
    result = minimize(lambda z: 0.01 * cost(z), z0, method="SLSQP",  # scaled for the line search
                      constraints=[{"type": "eq", "fun": equalities},
                                   {"type": "ineq", "fun": inequalities}],
                      options={"maxiter": 1000, "ftol": 1e-12})
    assert result.success, result.message
    return split(result.x)


def test_osqp_matches_an_independent_solution_of_the_same_qp():
    qp, *data = problem()
    points, info, x, _ = qp.solve()
    assert points is not None, info.status
    expected_points, expected_sigma = independent_solution(*data)
    np.testing.assert_allclose(points, expected_points, atol=2e-4)
    np.testing.assert_allclose(x[qp.nu:].reshape(4, 2), expected_sigma, atol=2e-4)
    assert expected_sigma[:3, 0].min() > 0.05  # the obstacle constraints bind


def test_an_infeasible_problem_is_reported_not_returned():
    qp, goal, initial, half_normals, offsets, lo, hi, *_ = problem()
    # the initial position outside the box it must stay in: no solution exists
    qp.set_problem(goal, initial, half_normals, offsets, lo + 10.0, hi + 10.0)
    points, info, _, _ = qp.solve()
    assert points is None
    assert "infeasible" in str(info.status)


def test_one_goal_per_sample_time_equals_the_repeated_goal():
    qp, goal, initial, half_normals, offsets, lo, hi, *_ = problem()
    expected, *_ = qp.solve()
    qp.set_problem(np.tile(goal, (len(TIMES), 1)), initial, half_normals, offsets, lo, hi)
    points, *_ = qp.solve()
    np.testing.assert_allclose(points, expected, atol=1e-6)
    # goal i pairs with sample time i: J_g's linear term is −2 λ_g Σ_i S_iᵀ g_i
    sliding = np.column_stack([np.linspace(0.5, 3.0, len(TIMES)), np.zeros(len(TIMES))])
    qp.set_problem(sliding, initial, half_normals, offsets, lo, hi)
    S = BASIS.sampling_matrix(TIMES, 0).reshape(len(TIMES), BASIS.dim, -1)
    expected_q = -2.0 * WEIGHTS[0] * np.einsum("hnu,hn->u", S, sliding)
    np.testing.assert_allclose(qp.q[:qp.nu], expected_q, atol=1e-12)
