"""``straight``: the reference planner that flies at full speed straight at the goal.

It ignores obstacles (so it crashes where one stands on the line) and exists to exercise the
harness. Each plan is a least-squares Bézier fit of a 1-D speed profile along the line from
the current position to the goal: speed ramps from the current along-line speed to
``max_speed`` at ``max_acceleration`` and ramps down to stop at the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.geometry.bezier import PiecewiseBezier, fit_positions
from pilot.planners.base import Observation, Plan, Planner
from pilot.world import Arena

FIT_SAMPLES = 61


def along_line_distance(times: np.ndarray, speed0: float, max_speed: float,
                        max_acceleration: float, length: float) -> np.ndarray:
    """Distance (m) covered at each time by an accelerate–cruise–brake profile that stops
    at ``length``; float[T]. Integrated at 10 ms, enough for a reference planner."""
    dt = 1e-2
    steps = int(np.ceil(times.max() / dt)) + 1
    s, v, out = 0.0, max(speed0, 0.0), np.empty(steps)
    for i in range(steps):
        out[i] = s
        braking = np.sqrt(max(2.0 * max_acceleration * (length - s), 0.0))
        v = min(v + max_acceleration * dt, max_speed, braking)
        s = min(s + v * dt, length)
    return np.interp(times, np.arange(steps) * dt, out)


@dataclass(frozen=True)
class StraightOptions:
    """Attributes: speed_fraction: the cruise speed as a fraction of the vehicle's limit,
    in (0, 1]."""

    speed_fraction: float = bounded(1.0, gt=0, le=1, kind="definition",
                                    note="a fraction of the vehicle's speed limit")

    def __post_init__(self) -> None:
        check_domains(self)


class StraightPlanner(Planner):
    name = "straight"
    options_type = StraightOptions

    def __init__(self, speed_fraction: float = 1.0) -> None:
        self.speed_fraction = StraightOptions(float(speed_fraction)).speed_fraction

    def plan(self, observation: Observation, privileged: Arena | None = None) -> Plan:
        ctx = self.context
        n = ctx.basis.dim
        position = observation.position_w[:n]
        to_goal = ctx.goal_w[:n] - position
        length = float(np.linalg.norm(to_goal))
        direction = to_goal / length if length > 1e-9 else np.zeros(n)
        speed0 = float(observation.velocity_w[:n] @ direction)
        times = np.linspace(0.0, ctx.basis.horizon, FIT_SAMPLES)
        s = along_line_distance(times, speed0, ctx.max_speed * self.speed_fraction,
                                ctx.max_acceleration, length)
        points = fit_positions(ctx.basis, times, position + s[:, None] * direction, position)
        return Plan(trajectory=PiecewiseBezier(points, ctx.basis.segment_duration))
