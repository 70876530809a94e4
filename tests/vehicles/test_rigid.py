"""The rigid quadrotor's numba step against the model written out in NumPy (the SE(3)
tracker of pilot.vehicles.quadrotor's docstring, matrix by matrix)."""

import math

import numpy as np

from pilot.vehicles import Quadrotor, Reference
from pilot.vehicles.quadrotor import desired_attitude


def so3_exp(omega: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(omega)
    k = np.array([[0.0, -omega[2], omega[1]], [omega[2], 0.0, -omega[0]],
                  [-omega[1], omega[0], 0.0]])
    if angle < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(angle) / angle * k + (1 - math.cos(angle)) / angle**2 * k @ k


def numpy_step(quad: Quadrotor, p, v, rot, rate, ref: Reference):
    """One step of the model in NumPy: returns (p, v, a, rot, rate)."""
    c, dt = quad.config, quad.dt
    g = np.array([0.0, 0.0, c.gravity])
    force = c.mass_kg * (ref.acceleration_w + g) - quad._kx * (p - ref.position_w) \
        - quad._kv * (v - ref.velocity_w)
    force[2] = max(force[2], 1e-3 * c.mass_kg * c.gravity)
    r_d = desired_attitude(force, ref.yaw)
    thrust = float(np.clip(force @ rot[:, 2], 0.0, quad._max_thrust))
    m = r_d.T @ rot - rot.T @ r_d
    e_r = 0.5 * np.array([m[2, 1], m[0, 2], m[1, 0]])
    rate = np.clip(rate + (-quad._k_rot * e_r - quad._k_rate * rate) / quad._inertia * dt,
                   -c.max_body_rate, c.max_body_rate)
    rot = rot @ so3_exp(rate * dt)
    a = thrust / c.mass_kg * rot[:, 2] - g
    v = v + a * dt
    return p + v * dt, v, a, rot, rate


def test_the_kernel_is_the_model_to_rounding():
    rng = np.random.default_rng(0)
    quad = Quadrotor()
    for _ in range(200):
        yaw = rng.uniform(-math.pi, math.pi)
        quad.reset(rng.uniform(-5, 5, 3), yaw, rng.uniform(0, 3))
        p, v, _, rot, rate = (x.copy() for x in quad.rigid_arrays)
        for _ in range(5):  # off-nominal states: a reference far off, turning fast
            ref = Reference(p + rng.normal(0, 1.0, 3), rng.normal(0, 2, 3),
                            rng.normal(0, 3, 3), p, rng.uniform(-math.pi, math.pi))
            p, v, a, rot, rate = numpy_step(quad, p, v, rot, rate, ref)
            state = quad.step(ref)
            np.testing.assert_allclose(state.position_w, p, rtol=0, atol=1e-12)
            np.testing.assert_allclose(state.velocity_w, v, rtol=0, atol=1e-11)
            np.testing.assert_allclose(state.acceleration_w, a, rtol=0, atol=1e-9)
            np.testing.assert_allclose(state.rotation_wb, rot, rtol=0, atol=1e-12)
            np.testing.assert_allclose(quad.rigid_arrays[4], rate, rtol=0, atol=1e-9)
