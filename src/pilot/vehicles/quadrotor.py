"""Quadrotor: a rigid body tracked by the Lee–Leok–McClamroch SE(3) geometric controller,
or a point mass with a first-order acceleration lag for quick runs (docs/design.md §7).

Rigid body (250-size): m = 0.75 kg, J = diag(2.5e-3, 2.1e-3, 4.3e-3) kg·m²; collective
thrust limited to ``thrust_to_weight`` × m g and body rates to ``max_body_rate`` (rad/s).
The controller (Lee et al., CDC 2010) tracks (p, v, a, ψ) from the plan:

    F = m (a_d + g e3) − k_x e_x − k_v e_v,  f = clip(F · R e3, 0, f_max)
    R_d from b3 = F/|F| and the heading ψ_d,  M = −K_R e_R − K_Ω Ω + Ω × J Ω

with k_x = m ω_p², k_v = 2 ζ m ω_p and per-axis K_R = J ω_a², K_Ω = 2 ζ J ω_a. Integration:
semi-implicit Euler, attitude by the exponential map (stays on SO(3)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pilot.errors import ConfigError
from pilot.geometry.frames import rotation_z
from pilot.validation import check_choice
from pilot.vehicles.base import Reference, Vehicle, VehicleState

E3 = np.array([0.0, 0.0, 1.0])
MODES = ("rigid", "point_mass")


@dataclass(frozen=True)
class QuadrotorConfig:
    """Quadrotor parameters (SI units); ``mode`` is ``rigid`` or ``point_mass``."""

    mode: str = "rigid"
    rate_hz: int = 200
    mass_kg: float = 0.75
    inertia_kgm2: tuple[float, float, float] = (2.5e-3, 2.1e-3, 4.3e-3)
    gravity: float = 9.81
    thrust_to_weight: float = 2.5
    max_body_rate: float = 8.0
    position_bandwidth: float = 4.0  # ω_p (rad/s)
    attitude_bandwidth: float = 25.0  # ω_a (rad/s)
    damping: float = 0.9  # ζ of both loops
    point_mass_lag_s: float = 0.05
    radius_m: float = 0.15
    max_speed: float = 3.0
    max_acceleration: float = 4.0

    def __post_init__(self) -> None:
        check_choice(self.mode, MODES, "quadrotor mode")
        positive = ("rate_hz", "mass_kg", "gravity", "max_body_rate", "position_bandwidth",
                    "attitude_bandwidth", "damping", "point_mass_lag_s", "radius_m",
                    "max_speed", "max_acceleration")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"QuadrotorConfig.{name} must be > 0, got {getattr(self, name)}")
        if self.thrust_to_weight <= 1:
            raise ConfigError("QuadrotorConfig.thrust_to_weight must exceed 1 to hover")


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for 3-vectors (np.cross costs ~25 µs a call, this ~1 µs)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def desired_attitude(force_w: np.ndarray, yaw: float) -> np.ndarray:
    """R_d with body z along ``force_w`` and body x as close to heading ``yaw`` as it allows."""
    b3 = force_w / math.sqrt(force_w @ force_w)
    b1c = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    b2 = cross(b3, b1c)
    b2 /= math.sqrt(b2 @ b2)
    return np.column_stack([cross(b2, b3), b2, b3])


def so3_exp(omega: np.ndarray) -> np.ndarray:
    """exp of the skew matrix of a rotation vector (rad): float[3, 3] (Rodrigues)."""
    angle = math.sqrt(omega @ omega)
    k = np.array([[0.0, -omega[2], omega[1]], [omega[2], 0.0, -omega[0]],
                  [-omega[1], omega[0], 0.0]])
    if angle < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(angle) / angle * k + (1 - math.cos(angle)) / angle**2 * k @ k


def vee(m: np.ndarray) -> np.ndarray:
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


class Quadrotor(Vehicle):
    plan_dim = 3

    def __init__(self, config: QuadrotorConfig | None = None) -> None:
        self.config = c = config or QuadrotorConfig()
        self.rate_hz, self.radius_m = c.rate_hz, c.radius_m
        self.max_speed, self.max_acceleration = c.max_speed, c.max_acceleration
        self._inertia = np.array(c.inertia_kgm2)
        wp, wa, z = c.position_bandwidth, c.attitude_bandwidth, c.damping
        self._kx, self._kv = c.mass_kg * wp**2, 2 * z * c.mass_kg * wp
        self._k_rot, self._k_rate = self._inertia * wa**2, 2 * z * self._inertia * wa
        self._max_thrust = c.thrust_to_weight * c.mass_kg * c.gravity
        self.reset(np.zeros(3), 0.0)

    def reset(self, position_w: np.ndarray, yaw: float, speed: float = 0.0) -> VehicleState:
        self._p = np.array(position_w, dtype=float)
        self._v = speed * np.array([math.cos(yaw), math.sin(yaw), 0.0])
        self._a = np.zeros(3)
        self._rot = rotation_z(yaw)
        self._rate = np.zeros(3)
        return self.state

    @property
    def state(self) -> VehicleState:
        yaw = math.atan2(self._rot[1, 0], self._rot[0, 0])
        return VehicleState(self._p.copy(), self._v.copy(), self._a.copy(), self._rot.copy(),
                            yaw)

    def step(self, reference: Reference) -> VehicleState:
        c, dt = self.config, self.dt
        g = c.gravity * E3
        e_x, e_v = self._p - reference.position_w, self._v - reference.velocity_w
        force = c.mass_kg * (reference.acceleration_w + g) - self._kx * e_x - self._kv * e_v
        if force[2] < 1e-3 * c.mass_kg * c.gravity:  # never command thrust downward
            force[2] = 1e-3 * c.mass_kg * c.gravity
        r_d = desired_attitude(force, reference.yaw)
        if c.mode == "point_mass":
            a_cmd = force / c.mass_kg - g
            thrust_acc = np.linalg.norm(a_cmd + g)
            if thrust_acc > self._max_thrust / c.mass_kg:
                a_cmd = (a_cmd + g) * (self._max_thrust / c.mass_kg / thrust_acc) - g
            self._a = self._a + (a_cmd - self._a) * (dt / c.point_mass_lag_s)
            self._rot = desired_attitude(self._a + g, reference.yaw)
        else:
            thrust = float(np.clip(force @ self._rot[:, 2], 0.0, self._max_thrust))
            e_r = 0.5 * vee(r_d.T @ self._rot - self._rot.T @ r_d)
            # J Ω̇ = M − Ω × JΩ with M = −K_R e_R − K_Ω Ω + Ω × JΩ: the gyroscopic terms cancel
            rate_dot = (-self._k_rot * e_r - self._k_rate * self._rate) / self._inertia
            self._rate = np.clip(self._rate + rate_dot * dt, -c.max_body_rate, c.max_body_rate)
            self._rot = self._rot @ so3_exp(self._rate * dt)
            self._a = thrust / c.mass_kg * self._rot[:, 2] - g
        self._v = self._v + self._a * dt
        self._p = self._p + self._v * dt
        return self.state
