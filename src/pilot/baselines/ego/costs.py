"""EGO-Planner's cost terms and their gradients (``bspline_optimizer.cpp``), in numba.

Each takes the control points ``q`` float[N, 3] (m, world) of a uniform cubic B-spline and
returns (cost, gradient float[N, 3]); the formulas are in :mod:`pilot.baselines.ego.optimizer`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

ORDER = 3


@numba.njit(cache=True)
def smoothness_cost(q):
    """(J_s, dJ_s/dQ float[N, 3])."""
    n = q.shape[0]
    grad = np.zeros_like(q)
    cost = 0.0
    for i in range(n - 3):
        jerk = q[i + 3] - 3 * q[i + 2] + 3 * q[i + 1] - q[i]
        cost += np.sum(jerk * jerk)
        tj = 2.0 * jerk
        grad[i] -= tj
        grad[i + 1] += 3 * tj
        grad[i + 2] -= 3 * tj
        grad[i + 3] += tj
    return cost, grad


@numba.njit(cache=True)
def collision_cost(q, owner, base, direction, clearance):
    """(J_c, gradient) over the {p, v} pairs; ``owner`` int64[K] the control point of
    each pair, ``base``/``direction`` float[K, 3]."""
    n = q.shape[0]
    grad = np.zeros_like(q)
    cost = 0.0
    a, b, c = 3 * clearance, -3 * clearance**2, clearance**3
    for k in range(owner.shape[0]):
        i = owner[k]
        if i < ORDER or i >= n - ORDER:
            continue
        dist = np.sum((q[i] - base[k]) * direction[k])
        err = clearance - dist
        if err < 0:
            continue
        if err < clearance:
            cost += err**3
            grad[i] += -3.0 * err * err * direction[k]
        else:
            cost += a * err * err + b * err + c
            grad[i] += -(2.0 * a * err + b) * direction[k]
    return cost, grad


@numba.njit(cache=True)
def feasibility_cost(q, dt, max_vel, max_acc):
    """(J_d, gradient): per-axis squared excess of the control-point velocity (× dt⁻²)
    and acceleration over their limits."""
    n = q.shape[0]
    grad = np.zeros_like(q)
    cost = 0.0
    inv2 = 1.0 / dt / dt
    for i in range(n - 1):
        for r in range(3):
            v = (q[i + 1, r] - q[i, r]) / dt
            excess = v - max_vel if v > max_vel else (v + max_vel if v < -max_vel else 0.0)
            if excess != 0.0:
                cost += excess * excess * inv2
                grad[i, r] += -2 * excess / dt * inv2
                grad[i + 1, r] += 2 * excess / dt * inv2
    for i in range(n - 2):
        for r in range(3):
            acc = (q[i + 2, r] - 2 * q[i + 1, r] + q[i, r]) * inv2
            excess = acc - max_acc if acc > max_acc else (acc + max_acc if acc < -max_acc
                                                          else 0.0)
            if excess != 0.0:
                cost += excess * excess
                grad[i, r] += 2 * excess * inv2
                grad[i + 1, r] += -4 * excess * inv2
                grad[i + 2, r] += 2 * excess * inv2
    return cost, grad


@numba.njit(cache=True)
def fitness_cost(q, reference):
    """(J_f, gradient): knot points ``(Q_{i−1} + 4Q_i + Q_{i+1})/6`` against the reference
    samples float[N−2, 3], in the ellipsoid metric (x·u)²/25 + ‖x × u‖²."""
    n = q.shape[0]
    grad = np.zeros_like(q)
    cost = 0.0
    for i in range(ORDER - 1, n - ORDER + 1):
        x = (q[i - 1] + 4 * q[i] + q[i + 1]) / 6.0 - reference[i - 1]
        u = reference[i] - reference[i - 2]
        norm = math.sqrt(np.sum(u * u))
        if norm > 0:
            u = u / norm
        xdotu = np.sum(x * u)
        cross = np.cross(x, u)
        cost += xdotu**2 / 25.0 + np.sum(cross * cross)
        df = 2 * xdotu / 25.0 * u + 2 * np.cross(u, cross)
        grad[i - 1] += df / 6
        grad[i] += 4 * df / 6
        grad[i + 1] += df / 6
    return cost, grad
