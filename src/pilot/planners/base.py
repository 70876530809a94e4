"""The planner interface: every planner (expert, students, baselines) is driven the same way.

The episode loop calls ``reset(context)`` once per trial and ``plan(observation,
privileged)`` at the planning rate (10 Hz). ``privileged`` (the :class:`~pilot.world.Arena`)
is passed only to planners whose class sets ``needs_privileged = True``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from pilot.errors import ConfigError
from pilot.geometry.bezier import BezierBasis, PiecewiseBezier
from pilot.geometry.bounds import Bounds

if TYPE_CHECKING:  # the privileged arena: the simulator's, not the onboard side's
    from pilot.world import Arena


@dataclass(frozen=True)
class Observation:
    """What the vehicle's own sensors give at one planning step (no privileged field).

    Attributes:
        time_s: time since the start of the trial (s).
        depth_m: float32[k, H, W] the last k depth frames, oldest first (z-depth, m; see
            :mod:`pilot.sensors.depth`), padded at the start by repeating the first frame.
        velocity_b: float[3] velocity in the body frame (m/s).
        acceleration_b: float[3] acceleration in the body frame (m/s², gravity excluded).
        goal_b: float[3] goal position relative to the vehicle, body frame (m).
        position_w: float[3] position from odometry (m, world).
        rotation_wb: float[3, 3] attitude from odometry (body to world).
    """

    time_s: float
    depth_m: np.ndarray
    velocity_b: np.ndarray
    acceleration_b: np.ndarray
    goal_b: np.ndarray
    position_w: np.ndarray
    rotation_wb: np.ndarray

    @property
    def goal_direction_b(self) -> np.ndarray:
        """float[3] unit vector toward the goal, body frame (zero at the goal)."""
        distance = np.linalg.norm(self.goal_b)
        return self.goal_b / distance if distance > 0 else np.zeros(3)

    @property
    def velocity_w(self) -> np.ndarray:
        return self.rotation_wb @ self.velocity_b

    @property
    def rotation_wh(self) -> np.ndarray:
        """float[3, 3] the heading frame h: gravity-aligned (z up), x along the body's
        heading (yaw only; the student's frame — see :mod:`pilot.data.schema`)."""
        x_axis = self.rotation_wb[:, 0]
        yaw = np.arctan2(x_axis[1], x_axis[0])
        c, s = np.cos(yaw), np.sin(yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def velocity_h(self) -> np.ndarray:
        """float[3] velocity in the heading frame (m/s)."""
        return self.rotation_wh.T @ self.velocity_w

    @property
    def acceleration_h(self) -> np.ndarray:
        """float[3] acceleration in the heading frame (m/s²)."""
        return self.rotation_wh.T @ self.acceleration_w

    @property
    def goal_h(self) -> np.ndarray:
        """float[3] goal relative to the vehicle in the heading frame (m)."""
        return self.rotation_wh.T @ (self.rotation_wb @ self.goal_b)

    @property
    def acceleration_w(self) -> np.ndarray:
        return self.rotation_wb @ self.acceleration_b


@dataclass(frozen=True)
class EpisodeContext:
    """What a planner is told at ``reset``: the task and the vehicle's limits.

    Attributes:
        platform: ``quadrotor`` or ``fixedwing``.
        goal_w: float[3] goal (m, world).
        bounds: the region to stay in.
        basis: the shape of the trajectories to return (its ``dim`` is the plan dimension:
            3 for the quadrotor, 2 — the horizontal plane — for the fixed-wing).
        max_speed, max_acceleration: norm limits (m/s, m/s²).
        min_speed: lower speed bound (m/s; 0 for the quadrotor).
        planning_period_s: time between two ``plan`` calls (s).
        vehicle_radius_m: the collision sphere.
        rng: the planner's own seeded generator for this trial.
    """

    platform: str
    goal_w: np.ndarray
    bounds: Bounds
    basis: BezierBasis
    max_speed: float
    max_acceleration: float
    min_speed: float
    planning_period_s: float
    vehicle_radius_m: float
    rng: np.random.Generator


@dataclass
class Plan:
    """A planner's answer: a trajectory, or (action-level planners) a velocity command.

    Attributes:
        trajectory: world-frame trajectory whose t = 0 is the planning time; ``basis.dim``
            coordinates (the first 2 of the world frame for the fixed-wing).
        velocity_command_w: float[dim] world-frame velocity to hold until the next plan (m/s);
            the loop turns it into a constant-velocity trajectory.
        compute_s: planning compute time (s), measured by the episode loop around ``plan``.
        info: planner-specific diagnostics (e.g. ``{"fallback": True}``), counted by the log.
    """

    trajectory: PiecewiseBezier | None = None
    velocity_command_w: np.ndarray | None = None
    compute_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if (self.trajectory is None) == (self.velocity_command_w is None):
            raise ConfigError("a Plan holds exactly one of trajectory or velocity_command_w")


@dataclass(frozen=True)
class NoOptions:
    """The options of a planner that takes none."""


class Planner(ABC):
    """Base class of every planner."""

    #: the name ``pilot.planners.make`` knows it by
    name: ClassVar[str]
    #: True: ``plan`` receives the arena as ``privileged``
    needs_privileged: ClassVar[bool] = False
    #: the dataclass whose fields are the constructor's options (``pilot.planners.make``
    #: coerces ``KEY=VALUE`` strings by its field types)
    options_type: ClassVar[type] = NoOptions

    def reset(self, context: EpisodeContext) -> None:
        """Start a new trial; the default keeps the context as ``self.context``."""
        self.context = context

    @abstractmethod
    def plan(self, observation: Observation, privileged: Arena | None = None) -> Plan:
        """Plan from the current observation (and the arena, if privileged)."""
