"""Fixed-wing aircraft: a unicycle at constant altitude tracked by L1 guidance (docs/design.md §7).

    ẋ = V cos ψ,  ẏ = V sin ψ,  ψ̇ = a_lat / V,  V ∈ [8, 12] m/s,  |a_lat| ≤ 16 m/s²

L1 guidance (Park, Deyst & How 2004) steers toward the planned point 1 s ahead:
``a_lat = 2 V² / L1 · sin η`` with L1 the distance to that point and η the angle from the
velocity to it. The speed follows the planned speed (clipped to the band) with a first-order
lag and at most ``max_longitudinal_acceleration``. The camera looks along the heading and
the body is kept level (bank is not modelled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.frames import rotation_z
from pilot.vehicles.base import Reference, Vehicle, VehicleState


@dataclass(frozen=True)
class FixedWingConfig:
    """Fixed-wing parameters (SI units)."""

    rate_hz: int = bounded(100, ge=10, le=2000, unit="Hz", kind="computational",
                           note="at least the 10 Hz planning rate it must divide; a step "
                                "costs ~0.1 ms of Python, so 2 kHz makes a trial 20× slower")
    altitude_m: float = bounded(10.0, gt=0, le=120.0, unit="m", kind="physical",
                                note="above the ground, below the 120 m (400 ft) ceiling "
                                     "small UAVs fly under")
    min_speed: float = bounded(8.0, gt=0, le=40.0, unit="m/s", kind="physical",
                               note="a stall speed; small fixed-wing UAVs fly 5–35 m/s")
    max_speed: float = bounded(12.0, gt=0, le=40.0, unit="m/s", kind="physical",
                               note="small fixed-wing UAVs fly 5–35 m/s")
    cruise_speed: float = bounded(10.0, gt=0, le=40.0, unit="m/s", kind="physical",
                                  note="small fixed-wing UAVs fly 5–35 m/s")
    max_lateral_acceleration: float = bounded(
        16.0, gt=0, le=60.0, unit="m/s²", kind="physical",
        note="g·tan φ: 60 m/s² is an 80° bank")
    max_longitudinal_acceleration: float = bounded(
        2.0, gt=0, le=20.0, unit="m/s²", kind="physical",
        note="~2 g, an aerobatic model's thrust-to-weight of 2")
    speed_lag_s: float = bounded(0.5, ge=0.01, le=10.0, unit="s", kind="physical",
                                 note="an airframe's speed responds in seconds; ≥ one 100 Hz "
                                      "physics step (a shorter lag overshoots)")
    radius_m: float = bounded(0.5, gt=0, le=5.0, unit="m", kind="physical",
                              note="a 10 m wingspan; the fixed-wing arenas' obstacles stand "
                                   "5 m from start and goal")

    def __post_init__(self) -> None:
        check_domains(self)
        if not 0 < self.min_speed <= self.cruise_speed <= self.max_speed:
            raise ConfigError("FixedWingConfig needs 0 < min_speed ≤ cruise_speed ≤ max_speed")
        if self.speed_lag_s < 1.0 / self.rate_hz:
            raise ConfigError(f"FixedWingConfig: speed_lag_s={self.speed_lag_s} is shorter "
                              f"than one physics step (1/rate_hz = {1 / self.rate_hz:g} s)")


def l1_lateral_acceleration(position: np.ndarray, heading: float, speed: float,
                            target: np.ndarray) -> float:
    """``2 V² / L1 · sin η`` toward ``target`` (float[2], m); 0 when on top of it."""
    to_target = target - position
    l1 = math.hypot(to_target[0], to_target[1])
    if l1 < 1e-6:
        return 0.0
    c, s = math.cos(heading), math.sin(heading)
    eta = math.atan2(c * to_target[1] - s * to_target[0], c * to_target[0] + s * to_target[1])
    return 2.0 * speed**2 / l1 * math.sin(eta)


class FixedWing(Vehicle):
    plan_dim = 2

    def __init__(self, config: FixedWingConfig | None = None) -> None:
        self.config = c = config or FixedWingConfig()
        self.rate_hz, self.radius_m = c.rate_hz, c.radius_m
        self.max_speed, self.min_speed = c.max_speed, c.min_speed
        self.max_acceleration = c.max_lateral_acceleration
        self.reset(np.array([0.0, 0.0, c.altitude_m]), 0.0)

    def reset(self, position_w: np.ndarray, yaw: float, speed: float = 0.0) -> VehicleState:
        if speed:
            raise ConfigError("the fixed-wing starts at its cruise speed; speed must be 0")
        self._xy = np.array(position_w[:2], dtype=float)
        self._heading, self._speed = float(yaw), self.config.cruise_speed
        self._acc, self._wind_xy = np.zeros(2), np.zeros(2)
        return self.state

    @property
    def state(self) -> VehicleState:
        c, s = math.cos(self._heading), math.sin(self._heading)
        z = self.config.altitude_m
        return VehicleState(np.array([*self._xy, z]),
                            np.array([self._speed * c + self._wind_xy[0],
                                      self._speed * s + self._wind_xy[1], 0.0]),
                            np.array([*self._acc, 0.0]), rotation_z(self._heading),
                            self._heading)

    def step(self, reference: Reference, wind_w: np.ndarray | None = None) -> VehicleState:
        """One step; speed and heading are air-relative, and the wind's horizontal part
        carries the ground track (its vertical part is taken up by the altitude hold)."""
        c, dt = self.config, self.dt
        a_lat = l1_lateral_acceleration(self._xy, self._heading, self._speed,
                                        np.asarray(reference.position_ahead_w[:2]))
        a_lat = float(np.clip(a_lat, -c.max_lateral_acceleration, c.max_lateral_acceleration))
        speed_cmd = float(np.clip(np.hypot(*reference.velocity_w[:2]), c.min_speed,
                                  c.max_speed))
        a_long = float(np.clip((speed_cmd - self._speed) / c.speed_lag_s,
                               -c.max_longitudinal_acceleration,
                               c.max_longitudinal_acceleration))
        cos_h, sin_h = math.cos(self._heading), math.sin(self._heading)
        self._acc = np.array([a_long * cos_h - a_lat * sin_h, a_long * sin_h + a_lat * cos_h])
        self._speed = float(np.clip(self._speed + a_long * dt, c.min_speed, c.max_speed))
        self._heading = math.remainder(self._heading + a_lat / self._speed * dt, 2 * math.pi)
        self._xy = self._xy + self._speed * dt * np.array([math.cos(self._heading),
                                                            math.sin(self._heading)])
        if wind_w is not None:
            self._wind_xy = np.asarray(wind_w, float)[:2].copy()
            self._xy = self._xy + self._wind_xy * dt
        return self.state
