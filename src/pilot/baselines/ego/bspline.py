"""Uniform cubic B-splines as EGO-Planner uses them (``uniform_bspline.cpp``).

A spline is ``N`` control points ``Q`` float[N, 3] (m, world) and a knot interval ``dt``
(s): knot interval ``k`` (t ∈ [k·dt, (k+1)·dt], t = 0 at the spline's start) is shaped by
``Q[k:k+4]``, so the spline lasts ``(N − 3)·dt``. Its velocity and acceleration are the
quadratic and linear B-splines of the control-point differences ``ΔQ/dt`` and ``Δ²Q/dt²``
(EGO's feasibility terms bound these per axis).

Also here: the exact conversion to one cubic Bézier per knot interval, de Boor evaluation
on any knot vector (the reference the tests check the fast paths against), EGO's
``parameterizeToBspline``, its feasibility check and ratio, and its time re-allocation
(``lengthenTime`` + re-parameterisation).
"""

from __future__ import annotations

import numpy as np

#: Bézier control points of one knot interval from its 4 B-spline control points.
BSPLINE_TO_BEZIER = np.array([[1, 4, 1, 0], [0, 4, 2, 0], [0, 2, 4, 0], [0, 1, 4, 1]]) / 6.0
#: Power-basis coefficients: p(s) = [1, s, s², s³] @ M @ Q[k:k+4], s ∈ [0, 1].
POWER = np.array([[1, 4, 1, 0], [-3, 0, 3, 0], [3, -6, 3, 0], [-1, 3, -3, 1]]) / 6.0


def duration(points: np.ndarray, dt: float) -> float:
    return (len(points) - 3) * dt


def evaluate(points: np.ndarray, dt: float, times: np.ndarray, order: int = 0) -> np.ndarray:
    """The ``order``-th derivative (0, 1, 2) at ``times`` (s, clamped to the span):
    float[T, 3]."""
    t = np.clip(np.asarray(times, dtype=float).reshape(-1), 0.0, duration(points, dt))
    k = np.minimum((t / dt).astype(int), len(points) - 4)
    s = t / dt - k
    if order == 0:
        powers = np.stack([np.ones_like(s), s, s**2, s**3], -1)
    elif order == 1:
        powers = np.stack([np.zeros_like(s), np.ones_like(s), 2 * s, 3 * s**2], -1) / dt
    else:
        powers = np.stack([np.zeros_like(s), np.zeros_like(s), 2 * np.ones_like(s), 6 * s],
                          -1) / dt**2
    weights = powers @ POWER  # [T, 4]
    window = points[k[:, None] + np.arange(4)]  # [T, 4, 3]
    return np.einsum("tj,tjd->td", weights, window)


def to_bezier(points: np.ndarray) -> np.ndarray:
    """Exact cubic Bézier pieces: float[N−3, 4, 3], piece k over knot interval k."""
    windows = np.stack([points[k:k + 4] for k in range(len(points) - 3)])
    return np.einsum("ij,kjd->kid", BSPLINE_TO_BEZIER, windows)


def uniform_knots(count: int, dt: float) -> np.ndarray:
    """The ``count + 4`` knots of a uniform cubic spline of ``count`` points, u_3 = 0."""
    return (np.arange(count + 4) - 3.0) * dt


def de_boor(knots: np.ndarray, points: np.ndarray, t: float) -> np.ndarray:
    """Position of the cubic B-spline (``knots``, ``points``) at ``t`` ∈ [u_3, u_N]:
    float[3] (EGO's ``evaluateDeBoor``)."""
    n = len(points)
    t = min(max(t, knots[3]), knots[n])
    k = 3
    while k < n - 1 and knots[k + 1] <= t:
        k += 1
    d = [points[j + k - 3].astype(float).copy() for j in range(4)]
    for r in range(1, 4):
        for j in range(3, r - 1, -1):
            i = j + k - 3
            alpha = (t - knots[i]) / (knots[i + 4 - r] - knots[i])
            d[j] = (1 - alpha) * d[j - 1] + alpha * d[j]
    return d[3]


def parameterize(dt: float, samples: np.ndarray, derivatives: np.ndarray) -> np.ndarray:
    """EGO's ``parameterizeToBspline``: control points float[K+2, 3] whose knot positions
    pass through ``samples`` float[K, 3] and whose end derivatives are ``derivatives``
    float[4, 3] = (v_start, v_end, a_start, a_end), in the least-squares sense (QR)."""
    k = len(samples)
    a = np.zeros((k + 4, k + 2))
    for i in range(k):
        a[i, i:i + 3] = np.array([1, 4, 1]) / 6.0
    a[k, 0:3] = np.array([-1, 0, 1]) / (2 * dt)
    a[k + 1, k - 1:k + 2] = np.array([-1, 0, 1]) / (2 * dt)
    a[k + 2, 0:3] = np.array([1, -2, 1]) / dt**2
    a[k + 3, k - 1:k + 2] = np.array([1, -2, 1]) / dt**2
    b = np.vstack([samples, derivatives])
    return np.linalg.lstsq(a, b, rcond=None)[0]


def feasibility(points: np.ndarray, dt: float, max_vel: float, max_acc: float,
                tolerance: float = 0.05) -> tuple[bool, float]:
    """EGO's ``checkFeasibility``: (feasible, ratio). Infeasible when a per-axis
    control-point velocity or acceleration exceeds its limit × (1 + tolerance) + 1e-4; the
    ratio ``max(v_peak / v_max, sqrt(a_peak / a_max))`` takes the peaks over the violating
    points only (−1 where none violates, as upstream)."""
    vel = np.diff(points, axis=0) / dt
    acc = np.diff(points, 2, axis=0) / dt**2
    bad_v = np.any(np.abs(vel) > max_vel * (1 + tolerance) + 1e-4, axis=1)
    bad_a = np.any(np.abs(acc) > max_acc * (1 + tolerance) + 1e-4, axis=1)
    v_peak = float(np.abs(vel[bad_v]).max()) if bad_v.any() else -1.0
    a_peak = float(np.abs(acc[bad_a]).max()) if bad_a.any() else -1.0
    ratio = max(v_peak / max_vel, np.sqrt(abs(a_peak) / max_acc))
    return not (bad_v.any() or bad_a.any()), float(ratio)


def lengthen_knots(count: int, dt: float, ratio: float) -> np.ndarray:
    """EGO's ``lengthenTime``: the uniform knots with those from u_6 on stretched so that
    the span u_5 … u_{len−6} grows by ``ratio`` (the first ones, and so the start state's
    timing, unchanged)."""
    u = uniform_knots(count, dt)
    first, last = 5, len(u) - 1 - 5
    delta = (ratio - 1.0) * (u[last] - u[first])
    increment = delta / (last - first)
    out = u.copy()
    out[first + 1:last + 1] += np.arange(1, last - first + 1) * increment
    out[last + 1:] += delta
    return out


def reparameterize(points: np.ndarray, dt: float, ratio: float,
                   derivatives: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """EGO's ``reparamBspline``: stretch the timing by ``ratio``, sample the stretched
    spline at N−3 equal intervals and fit a uniform spline to the samples with the same end
    derivatives. Returns (control points float[N', 3], the new dt, the samples float[·, 3],
    which the refinement's fitness term follows)."""
    knots = lengthen_knots(len(points), dt, ratio)
    total = knots[len(points)] - knots[3]
    new_dt = total / (len(points) - 3)
    times = np.arange(0.0, total + 1e-4, new_dt)
    samples = np.array([de_boor(knots, points, knots[3] + t) for t in times])
    return parameterize(new_dt, samples, derivatives), new_dt, samples
