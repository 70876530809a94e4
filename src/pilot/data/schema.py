"""The demonstration schema: episode outcomes, the per-step arrays and one episode.

The lowest layer that the simulator, the store, training and evaluation share (numpy only).

Frames: everything the student sees (but the depth image) or predicts is in the
**heading frame relative to the vehicle** at the planning time: h is gravity-aligned (z up)
with x along the body's heading (yaw only), and a world point p_w maps to
p_h = R_whᵀ (p_w − p_vehicle). Not the body frame itself: the quadrotor tilts up to ~22°
when it accelerates, and targets in the tilted frame depend on an attitude the network
does not observe (our first student, trained in the body frame, dived at every start). For
the fixed-wing (n = 2, its body is kept level) h is its body frame and the plane rotation
the top-left 2 × 2 block of R_wh.

Per planning step (T steps; M segments, m + 1 points, n plan dimensions, H samples, K
half-space slots, F polytope facets, J headings), see :data:`STEP_ARRAYS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: how an episode ends (the store keeps the index into this tuple)
OUTCOMES = ("success", "collision", "timeout", "out_of_bounds")

#: name → (dtype, description); the leading axis of each is the planning step
STEP_ARRAYS: dict[str, tuple[str, str]] = {
    "depth_mm": ("uint16", "[T, h, w] newest depth frame, z-depth in mm (0: invalid pixel)"),
    "time_s": ("float32", "[T] time since the episode start (s)"),
    "velocity_h": ("float32", "[T, 3] velocity, heading frame (m/s)"),
    "acceleration_h": ("float32", "[T, 3] acceleration, heading frame (m/s²)"),
    "goal_h": ("float32", "[T, 3] goal relative to the vehicle, heading frame (m)"),
    "position_w": ("float64", "[T, 3] position, world frame (m)"),
    "rotation_wb": ("float32", "[T, 3, 3] attitude, body to world"),
    "control_points_h": ("float32", "[T, M, m+1, n] expert plan, heading frame, relative (m)"),
    "accel_cmd_h": ("float32", "[T, H, n] expert plan's acceleration at t = 0, Δt, … "
                               "(H−1)Δt, Δt the planning period; row 0 is the command over "
                               "the next planning interval, heading frame (m/s²)"),
    "halfspace_normals_h": ("float32", "[T, H, K, n] obstacle half-spaces nᵀp(t_i) ≥ o at "
                                       "t_i = i·T_h/H, i = 1..H, heading frame, relative "
                                       "(unused slots: n = 0, o = 0)"),
    "halfspace_offsets_h": ("float32", "[T, H, K] their offsets o (m)"),
    "velocity_normals_h": ("float32", "[T, F, n] velocity polytope facets, heading frame"),
    "acceleration_normals_h": ("float32", "[T, F, n] acceleration polytope facets, heading"),
    "headings_h": ("float32", "[T, J, n] headings of the ‖v‖ ≥ v_min linearisation, heading "
                              "(zeros: no lower bound)"),
    "fallback": ("bool", "[T] the expert fell back (no QP solution) at this step"),
}

#: name → the shape of one row (the axes after the step axis): a number is a fixed size, a
#: name a size that every array naming it shares within a store (what the descriptions of
#: :data:`STEP_ARRAYS` write after ``[T, …``). The expert's half-space sample count (``H``)
#: and the acceleration command count (``Ha``) are equal by default but set apart (the
#: expert's ``horizon_samples`` and the planning rate), so they are not tied together.
STEP_ROWS: dict[str, tuple[str | int, ...]] = {
    "depth_mm": ("h", "w"),
    "time_s": (),
    "velocity_h": (3,),
    "acceleration_h": (3,),
    "goal_h": (3,),
    "position_w": (3,),
    "rotation_wb": (3, 3),
    "control_points_h": ("M", "m+1", "n"),
    "accel_cmd_h": ("Ha", "n"),
    "halfspace_normals_h": ("H", "K", "n"),
    "halfspace_offsets_h": ("H", "K"),
    "velocity_normals_h": ("F", "n"),
    "acceleration_normals_h": ("F", "n"),
    "headings_h": ("J", "n"),
    "fallback": (),
}


@dataclass
class Demonstration:
    """One flown episode, as arrays (``steps`` entries of :data:`STEP_ARRAYS`) plus what is
    recorded per episode."""

    seed: int
    arena: str
    outcome: str
    steps: dict[str, np.ndarray]
    velocity_bound: np.ndarray  # float[F] (m/s) right-hand sides of the velocity facets
    acceleration_bound: np.ndarray  # float[F] (m/s²)
    min_speed: float  # m/s
    expert_s: float  # wall time in the planner (s)
    render_s: float  # in the depth renderer (s)
    physics_s: float  # in the vehicle, SDF and log (s)

    @property
    def length(self) -> int:
        return len(self.steps["time_s"])
