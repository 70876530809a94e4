"""Quadrotor: a rigid body tracked by the Lee–Leok–McClamroch SE(3) geometric controller,
or a point mass with a first-order acceleration lag for quick runs (docs/design.md §7).

Rigid body (250-size): m = 0.75 kg, J = diag(2.5e-3, 2.1e-3, 4.3e-3) kg·m²; collective
thrust limited to ``thrust_to_weight`` × m g and body rates to ``max_body_rate`` (rad/s).
The controller (Lee et al., CDC 2010) tracks (p, v, a, ψ) from the plan:

    F = m (a_d + g e3) − k_x e_x − k_v e_v,  f = clip(F · R e3, 0, f_max)
    R_d from b3 = F/|F| and the heading ψ_d,  M = −K_R e_R − K_Ω Ω + Ω × J Ω

with k_x = m ω_p², k_v = 2 ζ m ω_p and per-axis K_R = J ω_a², K_Ω = 2 ζ J ω_a. Integration:
semi-implicit Euler, attitude by the exponential map (stays on SO(3)). The rigid step runs in
numba (:mod:`pilot.vehicles.rigid`), the same kernel the episode loop flies whole planning
intervals with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.frames import rotation_z
from pilot.validation import check_choice
from pilot.vehicles import rigid
from pilot.vehicles.base import Reference, Vehicle, VehicleState

E3 = np.array([0.0, 0.0, 1.0])
MODES = ("rigid", "point_mass")
#: linear rotor drag (1/s) in the world's x, y, z, of the order measured for small
#: quadrotors (Faessler et al., RA-L 2018): the wind's acceleration is this times its
#: velocity (:meth:`Quadrotor.step`)
WIND_DRAG_PER_S = np.array([0.4, 0.4, 0.2])


def wind_drag(wind_w: np.ndarray) -> np.ndarray:
    """float[..., 3]: the wind's acceleration (m/s², world) of wind velocities (m/s)."""
    return np.asarray(wind_w, float) * WIND_DRAG_PER_S


@dataclass(frozen=True)
class QuadrotorConfig:
    """Quadrotor parameters (SI units); ``mode`` is ``rigid`` or ``point_mass``."""

    mode: str = "rigid"
    rate_hz: int = bounded(200, ge=50, le=2000, unit="Hz", kind="computational",
                           note="below ~30 Hz the default loops (ω_a = 25 rad/s) no longer "
                                "settle under semi-implicit Euler; a rigid step costs ~30 µs "
                                "(numba, with its log row and judge), a point-mass one ~0.1 ms "
                                "of Python: 2 kHz makes their share 10× larger")
    mass_kg: float = bounded(0.75, ge=0.02, le=50.0, unit="kg", kind="physical",
                             note="a 20 g micro-quadrotor to a 50 kg heavy-lift multirotor")
    inertia_kgm2: tuple[float, float, float] = bounded(
        (2.5e-3, 2.1e-3, 4.3e-3), ge=1e-6, le=10.0, unit="kg·m²", kind="physical",
        note="principal moments, a micro-quadrotor's ~1e-5 to a heavy lifter's few kg·m²")
    gravity: float = bounded(9.81, ge=1.0, le=25.0, unit="m/s²", kind="physical",
                             note="a world's surface gravity: Mars 3.7, Earth 9.81, "
                                  "Jupiter 24.8")
    thrust_to_weight: float = bounded(2.5, gt=1.0, le=20.0, kind="physical",
                                      note="must exceed 1 to hover; racing quadrotors "
                                           "reach ~15")
    max_body_rate: float = bounded(8.0, gt=0, le=35.0, unit="rad/s", kind="physical",
                                   note="a MEMS gyro's 2000 °/s range")
    position_bandwidth: float = bounded(  # ω_p
        4.0, gt=0, le=10.0, unit="rad/s", kind="physical",
        note="the outer loop stays below the attitude loop: with ω_a = 25 rad/s the cascade "
             "no longer settles at ω_p = 12")
    attitude_bandwidth: float = bounded(  # ω_a
        25.0, gt=0, le=100.0, unit="rad/s", kind="physical",
        note="motors and propellers hold real attitude loops to tens of rad/s; at 200 Hz "
             "the integration diverges past ~150")
    damping: float = bounded(0.9, ge=0.1, le=3.0, kind="physical",  # ζ of both loops
                             note="a damping ratio (1: critical): below 0.1 the loops ring, "
                                  "above 3 they creep")
    point_mass_lag_s: float = bounded(
        0.05, ge=0.005, le=0.25, unit="s", kind="physical",
        note="real quadrotors respond in 20–100 ms; ≥ one 200 Hz physics step (a shorter "
             "lag overshoots), and past ~0.3 s the position loop oscillates")
    radius_m: float = bounded(0.15, gt=0, le=2.0, unit="m", kind="physical",
                              note="a 4 m-wide multirotor; the quadrotor arenas' gaps are "
                                   "1.3 m")
    max_speed: float = bounded(3.0, gt=0, le=20.0, unit="m/s", kind="physical",
                               note="the 7 m depth range leaves 0.35 s of warning at 20 m/s")
    max_acceleration: float = bounded(4.0, gt=0, le=50.0, unit="m/s²", kind="physical",
                                      note="~5 g, the most a racing quadrotor sustains")

    def __post_init__(self) -> None:
        check_choice(self.mode, MODES, "quadrotor mode")
        check_domains(self)
        # couplings the domains cannot say: the integration step against the loops' time
        # constants (a lag shorter than a step diverges to infinity)
        step_s = 1.0 / self.rate_hz
        if self.point_mass_lag_s < step_s:
            raise ConfigError(f"QuadrotorConfig: point_mass_lag_s={self.point_mass_lag_s} is "
                              f"shorter than one physics step (1/rate_hz = {step_s:g} s)")
        if self.attitude_bandwidth * step_s > 0.5:
            raise ConfigError(f"QuadrotorConfig: attitude_bandwidth × step = "
                              f"{self.attitude_bandwidth * step_s:g} > 0.5: the attitude loop "
                              f"does not settle at rate_hz={self.rate_hz}")
        if self.position_bandwidth >= self.attitude_bandwidth:
            raise ConfigError(f"QuadrotorConfig: position_bandwidth={self.position_bandwidth} "
                              f"must stay below attitude_bandwidth={self.attitude_bandwidth}")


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
        #: float64[16] the gains and limits packed for :mod:`pilot.vehicles.rigid`
        self.constants = rigid.constants(c.mass_kg, c.gravity, self._kx, self._kv,
                                         self._max_thrust, c.max_body_rate, self.dt,
                                         self._k_rot, self._k_rate, self._inertia)
        self.reset(np.zeros(3), 0.0)

    def reset(self, position_w: np.ndarray, yaw: float, speed: float = 0.0) -> VehicleState:
        self._p = np.array(position_w, dtype=float)
        self._v = speed * np.array([math.cos(yaw), math.sin(yaw), 0.0])
        self._a = np.zeros(3)
        self._rot = rotation_z(yaw)
        self._rate = np.zeros(3)
        return self.state

    @property
    def rigid_arrays(self) -> tuple[np.ndarray, ...]:
        """The state arrays the rigid kernels update in place: position, velocity,
        acceleration (float64[3], world), rotation_wb float64[3, 3], body rate float64[3]
        (valid until the next ``reset``)."""
        return self._p, self._v, self._a, self._rot, self._rate

    @property
    def state(self) -> VehicleState:
        yaw = math.atan2(self._rot[1, 0], self._rot[0, 0])
        return VehicleState(self._p.copy(), self._v.copy(), self._a.copy(), self._rot.copy(),
                            yaw)

    def step(self, reference: Reference, wind_w: np.ndarray | None = None) -> VehicleState:
        """One step; the wind acts as linear rotor drag, a = ``WIND_DRAG_PER_S`` · w (the
        drag of the vehicle's own motion through still air is taken as compensated by the
        tracker: the calm model)."""
        c, dt = self.config, self.dt
        external = np.zeros(3) if wind_w is None else wind_drag(wind_w)
        if c.mode == "rigid":
            rigid.step(self._p, self._v, self._a, self._rot, self._rate,
                       np.asarray(reference.position_w, float),
                       np.asarray(reference.velocity_w, float),
                       np.asarray(reference.acceleration_w, float), float(reference.yaw),
                       self.constants, external)
            return self.state
        g = c.gravity * E3  # the point mass
        e_x, e_v = self._p - reference.position_w, self._v - reference.velocity_w
        force = c.mass_kg * (reference.acceleration_w + g) - self._kx * e_x - self._kv * e_v
        if force[2] < 1e-3 * c.mass_kg * c.gravity:  # never command thrust downward
            force[2] = 1e-3 * c.mass_kg * c.gravity
        a_cmd = force / c.mass_kg - g
        thrust_acc = np.linalg.norm(a_cmd + g)
        if thrust_acc > self._max_thrust / c.mass_kg:
            a_cmd = (a_cmd + g) * (self._max_thrust / c.mass_kg / thrust_acc) - g
        self._a = self._a + (a_cmd - self._a) * (dt / c.point_mass_lag_s)
        self._rot = desired_attitude(self._a + g, reference.yaw)
        self._v = self._v + (self._a + external) * dt
        self._p = self._p + self._v * dt
        return self.state
