"""Fly one demonstration and turn every planning step into the dataset's arrays.

Frames: everything the student sees or predicts is in the **body frame relative to the
vehicle** at the planning time: a world point p_w maps to p_b = R_wbᵀ (p_w − p_vehicle).
For the fixed-wing (n = 2, its body is kept level) the plane rotation is the top-left
2 × 2 block of R_wb.

Per planning step (T steps; M segments, m + 1 points, n plan dimensions, H samples, K
half-space slots, F polytope facets, J headings), see :data:`STEP_ARRAYS`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from pilot.planners.base import Planner
from pilot.sim.episode import Episode, EpisodeConfig
from pilot.world import Arena

#: name → (dtype, description); the leading axis of each is the planning step
STEP_ARRAYS: dict[str, tuple[str, str]] = {
    "depth_mm": ("uint16", "[T, h, w] newest depth frame, z-depth in mm (0: invalid pixel)"),
    "time_s": ("float32", "[T] time since the episode start (s)"),
    "velocity_b": ("float32", "[T, 3] velocity, body frame (m/s)"),
    "acceleration_b": ("float32", "[T, 3] acceleration, body frame (m/s²)"),
    "goal_b": ("float32", "[T, 3] goal relative to the vehicle, body frame (m)"),
    "position_w": ("float64", "[T, 3] position, world frame (m)"),
    "rotation_wb": ("float32", "[T, 3, 3] attitude, body to world"),
    "control_points_b": ("float32", "[T, M, m+1, n] expert plan, body frame, relative (m)"),
    "accel_cmd_b": ("float32", "[T, H, n] expert plan's acceleration at t = 0, Δt, … "
                               "(H−1)Δt, Δt the planning period; row 0 is the command over "
                               "the next planning interval, body frame (m/s²)"),
    "halfspace_normals_b": ("float32", "[T, H, K, n] obstacle half-spaces nᵀp(t_i) ≥ o at "
                                       "t_i = i·T_h/H, i = 1..H, body frame, relative "
                                       "(unused slots: n = 0, o = 0)"),
    "halfspace_offsets_b": ("float32", "[T, H, K] their offsets o (m)"),
    "velocity_normals_b": ("float32", "[T, F, n] velocity polytope facets, body frame"),
    "acceleration_normals_b": ("float32", "[T, F, n] acceleration polytope facets, body"),
    "headings_b": ("float32", "[T, J, n] headings of the ‖v‖ ≥ v_min linearisation, body "
                              "(zeros: no lower bound)"),
    "fallback": ("bool", "[T] the expert fell back (no QP solution) at this step"),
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


def _keep_most_active(normals: np.ndarray, offsets: np.ndarray, p_bar: np.ndarray,
                      slots: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``slots`` half-spaces per sample: the ``slots`` closest to active at the
    expert's own plan (largest o − nᵀp). Unused slots (o = −inf) become n = 0, o = 0."""
    used = np.isfinite(offsets)
    normals = np.where(used[..., None], normals, 0.0)
    offsets = np.where(used, offsets, 0.0)
    if normals.shape[1] > slots:
        violation = np.where(used, offsets - np.einsum("hkn,hn->hk", normals, p_bar), -np.inf)
        order = np.argsort(-violation, axis=1, kind="stable")[:, :slots]
        normals = np.take_along_axis(normals, order[..., None], axis=1)
        offsets = np.take_along_axis(offsets, order, axis=1)
    elif normals.shape[1] < slots:
        pad = slots - normals.shape[1]
        normals = np.pad(normals, ((0, 0), (0, pad), (0, 0)))
        offsets = np.pad(offsets, ((0, 0), (0, pad)))
    return normals, offsets


def record_demonstration(planner: Planner, arena: Arena, seed: int,
                         config: EpisodeConfig, slots: int) -> Demonstration:
    """Fly ``planner`` (a trajectory planner that reports ``info["constraints"]``, i.e. the
    expert) through ``arena`` with sensor-noise seed ``seed`` and record every step.

    ``slots`` is K, the half-spaces kept per sample time.
    """
    episode = Episode(arena, seed, config=config)
    observation = episode.reset()
    planner.reset(episode.context())
    basis = episode.basis
    n = basis.dim
    dt = 1.0 / config.planning_hz
    horizon = basis.num_segments * basis.segment_duration
    H = round(horizon / dt)
    accel_times = np.arange(H) * dt
    rows: dict[str, list] = {name: [] for name in STEP_ARRAYS}
    expert_s = 0.0
    constraints = None
    while observation is not None:
        started = time.perf_counter()
        plan = planner.plan(observation, arena if planner.needs_privileged else None)
        plan.compute_s = time.perf_counter() - started
        expert_s += plan.compute_s
        constraints = plan.info.get("constraints")
        if plan.trajectory is None or constraints is None:
            raise ValueError(f"planner {planner.name!r} gives no trajectory with constraints; "
                             f"only the expert can be recorded")
        r_bw = observation.rotation_wb.T[:n, :n]  # world → body, plan dimensions
        p0 = observation.position_w[:n]
        trajectory = plan.trajectory
        rows["depth_mm"].append(np.clip(np.round(observation.depth_m[-1] * 1000.0), 0, 65535))
        rows["time_s"].append(observation.time_s)
        rows["velocity_b"].append(observation.velocity_b)
        rows["acceleration_b"].append(observation.acceleration_b)
        rows["goal_b"].append(observation.goal_b)
        rows["position_w"].append(observation.position_w)
        rows["rotation_wb"].append(observation.rotation_wb)
        rows["control_points_b"].append((trajectory.control_points - p0) @ r_bw.T)
        rows["accel_cmd_b"].append(trajectory.acceleration(accel_times) @ r_bw.T)
        p_bar = trajectory.position(constraints.sample_times)
        normals, offsets = _keep_most_active(constraints.normals, constraints.offsets, p_bar,
                                             slots)
        # nᵀ p_w ≥ o  ⇔  (R n)ᵀ p_b ≥ o − nᵀ p0
        rows["halfspace_normals_b"].append(normals @ r_bw.T)
        rows["halfspace_offsets_b"].append(offsets - normals @ p0)
        rows["velocity_normals_b"].append(constraints.velocity_normals @ r_bw.T)
        rows["acceleration_normals_b"].append(constraints.acceleration_normals @ r_bw.T)
        J = basis.num_segments * basis.degree - 2
        headings = (np.zeros((J, n)) if constraints.headings is None
                    else constraints.headings @ r_bw.T)
        rows["headings_b"].append(headings)
        rows["fallback"].append(bool(plan.info.get("fallback", False)))
        observation = episode.advance(plan)
    steps = {name: np.asarray(rows[name]).astype(dtype)
             for name, (dtype, _) in STEP_ARRAYS.items()}
    return Demonstration(
        seed=int(seed), arena=arena.name, outcome=episode.outcome, steps=steps,
        velocity_bound=np.asarray(constraints.velocity_bound, dtype=float),
        acceleration_bound=np.asarray(constraints.acceleration_bound, dtype=float),
        min_speed=float(constraints.min_speed), expert_s=expert_s,
        render_s=episode.render_s, physics_s=episode.physics_s)
