"""Fly one demonstration and turn every planning step into the dataset's arrays
(:mod:`pilot.data.schema` states their frames, shapes and units)."""

from __future__ import annotations

import time

import numpy as np

from pilot.data.schema import STEP_ARRAYS, Demonstration
from pilot.errors import ConfigError, NonFiniteError
from pilot.geometry.bezier import PiecewiseBezier
from pilot.planners.base import Plan, Planner
from pilot.sim.episode import Episode, EpisodeConfig
from pilot.world import Arena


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


def perturbed(trajectory: PiecewiseBezier, velocity: np.ndarray) -> PiecewiseBezier:
    """``trajectory`` plus the drift velocity·t (exact: a line is a Bézier)."""
    b = trajectory.basis
    times = (np.arange(b.num_segments)[:, None]
             + np.arange(b.degree + 1)[None] / b.degree) * b.segment_duration
    return PiecewiseBezier(trajectory.control_points + times[..., None] * velocity,
                           b.segment_duration)


class StepRecorder:
    """The dataset's rows of one episode, one planning step at a time: the observation the
    vehicle saw and the expert's plan and constraints from it (frames and shapes:
    :mod:`pilot.data.schema`)."""

    def __init__(self, episode: Episode, seed: int, slots: int) -> None:
        self.episode, self.seed, self.slots = episode, int(seed), slots
        basis = episode.basis
        dt = 1.0 / episode.config.planning_hz
        self._accel_times = np.arange(round(basis.num_segments * basis.segment_duration / dt)) * dt
        self.rows: dict[str, list] = {name: [] for name in STEP_ARRAYS}
        self.constraints = None

    def add(self, observation, plan: Plan, expert_name: str) -> None:
        """Record one step: ``plan`` is the expert's, with ``info["constraints"]``.

        Raises:
            ConfigError: a plan without a trajectory or constraints (not the expert's).
            NonFiniteError: a depth frame with a NaN or an infinity (stored as uint16 it
                would read as an invalid pixel).
        """
        rows, basis = self.rows, self.episode.basis
        n = basis.dim
        constraints = plan.info.get("constraints")
        if plan.trajectory is None or constraints is None:
            raise ConfigError(f"planner {expert_name!r} gives no trajectory with constraints; "
                              f"only the expert can be recorded")
        self.constraints = constraints
        r_hw = observation.rotation_wh.T[:n, :n]  # world → heading frame, plan dimensions
        p0 = observation.position_w[:n]
        trajectory = plan.trajectory
        depth = observation.depth_m[-1]
        if not np.all(np.isfinite(depth)):  # the uint16 cast would hide it as 0 (invalid)
            raise NonFiniteError(f"episode seed {self.seed}: depth_m is not finite at step "
                                 f"{len(rows['time_s'])} ({int(np.sum(~np.isfinite(depth)))} "
                                 f"pixels); the camera gives finite depth, 0 where invalid")
        rows["depth_mm"].append(np.clip(np.round(depth * 1000.0), 0, 65535))
        rows["time_s"].append(observation.time_s)
        rows["velocity_h"].append(observation.velocity_h)
        rows["acceleration_h"].append(observation.acceleration_h)
        rows["goal_h"].append(observation.goal_h)
        rows["position_w"].append(observation.position_w)
        rows["rotation_wb"].append(observation.rotation_wb)
        rows["control_points_h"].append((trajectory.control_points - p0) @ r_hw.T)
        rows["accel_cmd_h"].append(trajectory.acceleration(self._accel_times) @ r_hw.T)
        p_bar = trajectory.position(constraints.sample_times)
        normals, offsets = _keep_most_active(constraints.normals, constraints.offsets, p_bar,
                                             self.slots)
        # nᵀ p_w ≥ o  ⇔  (R n)ᵀ p_h ≥ o − nᵀ p0
        rows["halfspace_normals_h"].append(normals @ r_hw.T)
        rows["halfspace_offsets_h"].append(offsets - normals @ p0)
        rows["velocity_normals_h"].append(constraints.velocity_normals @ r_hw.T)
        rows["acceleration_normals_h"].append(constraints.acceleration_normals @ r_hw.T)
        J = basis.num_segments * basis.degree - 2
        headings = (np.zeros((J, n)) if constraints.headings is None
                    else constraints.headings @ r_hw.T)
        rows["headings_h"].append(headings)
        rows["fallback"].append(bool(plan.info.get("fallback", False)))

    def demonstration(self, arena: Arena, expert_s: float) -> Demonstration:
        """The recorded episode (after the episode has ended)."""
        steps = {name: np.asarray(self.rows[name]).astype(dtype)
                 for name, (dtype, _) in STEP_ARRAYS.items()}
        c, episode = self.constraints, self.episode
        return Demonstration(
            seed=self.seed, arena=arena.name, outcome=episode.outcome, steps=steps,
            velocity_bound=np.asarray(c.velocity_bound, dtype=float),
            acceleration_bound=np.asarray(c.acceleration_bound, dtype=float),
            min_speed=float(c.min_speed), expert_s=expert_s, render_s=episode.render_s,
            physics_s=episode.physics_s)


def timed_plan(planner: Planner, observation, arena: Arena) -> Plan:
    """``planner``'s plan, its ``compute_s`` measured."""
    started = time.perf_counter()
    plan = planner.plan(observation, arena if planner.needs_privileged else None)
    plan.compute_s = time.perf_counter() - started
    return plan


def record_demonstration(planner: Planner, arena: Arena, seed: int,
                         config: EpisodeConfig, slots: int,
                         perturb_mps: float = 0.0) -> Demonstration:
    """Fly ``planner`` (a trajectory planner that reports ``info["constraints"]``, i.e. the
    expert) through ``arena`` with sensor-noise seed ``seed`` and record every step.

    ``slots`` is K, the half-spaces kept per sample time. ``perturb_mps`` > 0 (DART-style
    noise injection): the vehicle flies the expert's plan plus a horizontal drift
    u·t, u ~ N(0, perturb_mps² I) drawn afresh at every planning step from the episode's own
    stream, while the expert's unperturbed plan is recorded — so the data holds the
    expert's corrections from states a little off its own path, the states an imitating
    student drifts into.

    Raises:
        ConfigError, NonFiniteError: see :meth:`StepRecorder.add`; the other arrays are
            checked when the store takes the episode (:meth:`pilot.data.store.DemoStore.append`).
    """
    episode = Episode(arena, seed, config=config)
    observation = episode.reset()
    planner.reset(episode.context())
    recorder = StepRecorder(episode, seed, slots)
    drift_rng = np.random.default_rng(np.random.SeedSequence(int(seed)).spawn(3)[2])
    expert_s = 0.0
    while observation is not None:
        plan = timed_plan(planner, observation, arena)
        expert_s += plan.compute_s
        recorder.add(observation, plan, planner.name)
        if perturb_mps > 0:
            drift = np.zeros(episode.basis.dim)
            drift[:2] = drift_rng.normal(0.0, perturb_mps, 2)
            plan = Plan(trajectory=perturbed(plan.trajectory, drift), info=plan.info)
        observation = episode.advance(plan)
    return recorder.demonstration(arena, expert_s)
