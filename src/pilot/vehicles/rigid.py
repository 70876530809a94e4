"""The rigid quadrotor's physics step in numba: the one implementation of
``Quadrotor.step``'s rigid mode (:mod:`pilot.vehicles.quadrotor` states the model), which the
vehicle, the episode loop's flight kernel (:mod:`pilot.sim.flight`) and the NavRL-style
vector env all call, so that one step is the same arithmetic wherever it runs.

State arrays (world frame, updated in place): position float64[3] (m), velocity float64[3]
(m/s), acceleration float64[3] (m/s²), rotation_wb float64[3, 3], body rate float64[3]
(rad/s). The vehicle's gains and limits travel packed in one float64 array
(:func:`constants`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# indices into the packed constants (``constants``)
MASS, GRAVITY, KX, KV, MAX_THRUST, MAX_RATE, DT = range(7)
K_ROT, K_RATE, INERTIA = 7, 10, 13  # three each
SIZE = 16


def constants(mass_kg: float, gravity: float, kx: float, kv: float, max_thrust: float,
              max_body_rate: float, dt: float, k_rot: np.ndarray, k_rate: np.ndarray,
              inertia: np.ndarray) -> np.ndarray:
    """float64[16]: the tracker's gains and limits, packed for the kernels."""
    return np.array([mass_kg, gravity, kx, kv, max_thrust, max_body_rate, dt, *k_rot,
                     *k_rate, *inertia], dtype=float)


@njit(cache=True, inline="always")
def _at_b(a, b, r, c):
    """(aᵀ b)[r, c] of 3 × 3 matrices."""
    return a[0, r] * b[0, c] + a[1, r] * b[1, c] + a[2, r] * b[2, c]


@njit(cache=True, inline="always")
def _matmul(a, b):
    """a b of 3 × 3 matrices (numba's ``@`` needs SciPy's BLAS)."""
    out = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            out[r, c] = a[r, 0] * b[0, c] + a[r, 1] * b[1, c] + a[r, 2] * b[2, c]
    return out


@njit(cache=True, inline="always")
def rigid_step(p, v, acc, rot, rate, rx, ry, rz, vx, vy, vz, ax, ay, az, yaw, q, wx, wy, wz):
    """One physics step toward the reference (position r, velocity v_r, acceleration a_r,
    heading ``yaw`` in rad), in place: the SE(3) tracker's force and attitude error, the
    body rate clipped, the attitude by the exponential map, then semi-implicit Euler.
    (wx, wy, wz): an external acceleration (m/s², world; the wind's drag), unknown to the
    tracker; zeros add nothing."""
    m, g, dt = q[MASS], q[GRAVITY], q[DT]
    f0 = m * (ax + 0.0) - q[KX] * (p[0] - rx) - q[KV] * (v[0] - vx)
    f1 = m * (ay + 0.0) - q[KX] * (p[1] - ry) - q[KV] * (v[1] - vy)
    f2 = m * (az + g) - q[KX] * (p[2] - rz) - q[KV] * (v[2] - vz)
    if f2 < 1e-3 * m * g:  # never command thrust downward
        f2 = 1e-3 * m * g
    n = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)  # R_d: body z along F, body x toward yaw
    b30, b31, b32 = f0 / n, f1 / n, f2 / n
    c0, c1 = math.cos(yaw), math.sin(yaw)
    b20, b21, b22 = b31 * 0.0 - b32 * c1, b32 * c0 - b30 * 0.0, b30 * c1 - b31 * c0
    n2 = math.sqrt(b20 * b20 + b21 * b21 + b22 * b22)
    b20, b21, b22 = b20 / n2, b21 / n2, b22 / n2
    rd = np.empty((3, 3))
    rd[0, 0], rd[1, 0], rd[2, 0] = b21 * b32 - b22 * b31, b22 * b30 - b20 * b32, \
        b20 * b31 - b21 * b30
    rd[0, 1], rd[1, 1], rd[2, 1] = b20, b21, b22
    rd[0, 2], rd[1, 2], rd[2, 2] = b30, b31, b32
    thrust = min(max(f0 * rot[0, 2] + f1 * rot[1, 2] + f2 * rot[2, 2], 0.0), q[MAX_THRUST])
    # e_R = ½ vee(R_dᵀR − RᵀR_d), vee(M) = (M₂₁, M₀₂, M₁₀)
    e0 = 0.5 * (_at_b(rd, rot, 2, 1) - _at_b(rot, rd, 2, 1))
    e1 = 0.5 * (_at_b(rd, rot, 0, 2) - _at_b(rot, rd, 0, 2))
    e2 = 0.5 * (_at_b(rd, rot, 1, 0) - _at_b(rot, rd, 1, 0))
    # J Ω̇ = M − Ω × JΩ with M = −K_R e_R − K_Ω Ω + Ω × JΩ: the gyroscopic terms cancel
    for i, e in ((0, e0), (1, e1), (2, e2)):
        rate_dot = (-q[K_ROT + i] * e - q[K_RATE + i] * rate[i]) / q[INERTIA + i]
        rate[i] = min(max(rate[i] + rate_dot * dt, -q[MAX_RATE]), q[MAX_RATE])
    w0, w1, w2 = rate[0] * dt, rate[1] * dt, rate[2] * dt
    k = np.array([[0.0, -w2, w1], [w2, 0.0, -w0], [-w1, w0, 0.0]])  # so3_exp(rate·dt)
    angle = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    ex = np.eye(3) + k
    if angle >= 1e-12:
        ex = np.eye(3) + math.sin(angle) / angle * k + _matmul((1 - math.cos(angle))
                                                               / angle ** 2 * k, k)
    rot[:, :] = _matmul(rot, ex)
    w_ext = (wx, wy, wz)
    for i in range(3):
        acc[i] = thrust / m * rot[i, 2] - (g if i == 2 else 0.0) + w_ext[i]
        v[i] = v[i] + acc[i] * dt
        p[i] = p[i] + v[i] * dt


@njit(cache=True)
def step(p, v, acc, rot, rate, position_ref, velocity_ref, acceleration_ref, yaw, q, external):
    """:func:`rigid_step` with the reference and the external acceleration as float64[3]
    arrays (the vehicle's call)."""
    rigid_step(p, v, acc, rot, rate, position_ref[0], position_ref[1], position_ref[2],
               velocity_ref[0], velocity_ref[1], velocity_ref[2], acceleration_ref[0],
               acceleration_ref[1], acceleration_ref[2], yaw, q, external[0], external[1],
               external[2])
