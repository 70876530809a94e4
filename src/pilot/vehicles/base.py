"""What every vehicle model shares: the tracking reference, the state and the interface.

World frame, metres, seconds, radians. A vehicle is stepped at its physics rate by the
episode loop (:mod:`pilot.sim.episode`), the only place that steps time.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Reference:
    """What the tracker is asked to follow at one physics step, sampled from the plan.

    Attributes:
        position_w, velocity_w, acceleration_w: float[3] planned state now (m, m/s, m/s²).
        position_ahead_w: float[3] planned position 1 s ahead (the L1 guidance point).
        yaw: desired yaw (rad), from the shared yaw rule.
    """

    position_w: np.ndarray
    velocity_w: np.ndarray
    acceleration_w: np.ndarray
    position_ahead_w: np.ndarray
    yaw: float


@dataclass(frozen=True)
class VehicleState:
    """A snapshot of the vehicle.

    Attributes:
        position_w, velocity_w: float[3] (m, m/s).
        acceleration_w: float[3] actual acceleration (m/s²).
        rotation_wb: float[3, 3] body-to-world attitude.
        yaw: heading (rad).
    """

    position_w: np.ndarray
    velocity_w: np.ndarray
    acceleration_w: np.ndarray
    rotation_wb: np.ndarray
    yaw: float


class Vehicle(ABC):
    """A vehicle model with its tracking controller."""

    #: physics steps per second
    rate_hz: int
    #: collision sphere radius (m)
    radius_m: float
    #: the norm limits the planners must respect: speed (m/s) and acceleration (m/s²)
    max_speed: float
    min_speed: float | None = None  # the stall bound (m/s); None: the vehicle may hover
    max_acceleration: float
    #: the planned trajectory's spatial dimension (3: full 3-D, 2: the horizontal plane)
    plan_dim: int

    @abstractmethod
    def reset(self, position_w: np.ndarray, yaw: float, speed: float = 0.0) -> VehicleState:
        """Place the vehicle heading along ``yaw``: the quadrotor level, moving at ``speed``
        (m/s) along it; the fixed-wing at cruise speed (``speed`` must be 0)."""

    @abstractmethod
    def step(self, reference: Reference, wind_w: np.ndarray | None = None) -> VehicleState:
        """Advance one physics step (``1 / rate_hz`` s) tracking ``reference``; ``wind_w``
        float[3] the wind (m/s, world), None in still air (each vehicle states how the wind
        acts on it)."""

    @property
    def dt(self) -> float:
        return 1.0 / self.rate_hz
