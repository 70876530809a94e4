"""The episode loop: the one place that steps time (docs/design.md §2, §4, §5).

Physics runs at the vehicle's rate (quadrotor 200 Hz, fixed-wing 100 Hz; the rigid
quadrotor's whole interval in one numba call, :mod:`pilot.sim.flight`); every
``1 / planning_hz`` s the depth camera renders, the k-frame history advances and the planner
is asked for a new plan. Between plans the vehicle tracks the latest plan, sampled at every
physics step; the quadrotor's yaw follows the shared rule (aim at the planned position 1 s
ahead, rate limited), the fixed-wing's camera looks along its heading.

A trial ends at the first of (checked in this order at every physics step):
``collision`` (exact SDF < vehicle radius), ``out_of_bounds`` (outside ``arena.bounds``),
``success`` (within the goal tolerance), ``timeout`` (2.5 × straight-line distance / max
speed). The same seed replays the same trial exactly (compute times aside).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pilot.data.schema import OUTCOMES
from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.bezier import BezierBasis, PiecewiseBezier
from pilot.geometry.plan import DEFAULT_PLAN, PLAN_DOMAINS, PlanSpec
from pilot.planners import planner_class
from pilot.planners.base import EpisodeContext, Observation, Plan, Planner
from pilot.sensors import DepthCamera
from pilot.sim import flight
from pilot.sim.conditions import Conditions, Disturbances
from pilot.sim.log import EpisodeLog
from pilot.validation import coerce_options
from pilot.vehicles import Quadrotor, Reference, Vehicle, make_vehicle, vehicle_options
from pilot.vehicles.quadrotor import wind_drag
from pilot.world import Arena

GOAL_TOLERANCE_M = {"quadrotor": 0.5, "fixedwing": 3.0}
__all__ = ["OUTCOMES", "Episode", "EpisodeConfig", "run_episode"]


@dataclass(frozen=True)
class EpisodeConfig:
    """How a trial is flown. Defaults follow docs/design.md §4–§8.

    Attributes:
        planning_hz: plans (and depth frames) per second; must divide the physics rate.
        history: k, depth frames in the observation.
        depth_height, depth_width: network resolution of the camera (px).
        depth_noise: apply the seeded stereo noise model.
        degree, segments, segment_duration_s: the plan's Bézier shape (m, M, T_s;
            :class:`~pilot.geometry.plan.PlanSpec`, ``plan``).
        yaw_rate_max: the yaw rule's rate limit (rad/s).
        lookahead_s: how far ahead on the plan the yaw rule and L1 guidance aim (s).
        time_limit_factor: time limit = factor × straight-line distance / max speed.
        goal_tolerance_m: success radius; None: 0.5 m quadrotor, 3 m fixed-wing.
        vehicle: options of the vehicle's config (e.g. ``{"mode": "point_mass"}``).
    """

    planning_hz: int = bounded(10, ge=1, le=200, unit="Hz", kind="computational",
                               note="a depth frame and a plan each period, at most one per "
                                    "physics step (the quadrotor's 200 Hz; the rate must "
                                    "divide the physics rate)")
    history: int = bounded(10, ge=1, le=100, kind="computational",
                           note="k frames held per observation (k·H·W floats); the "
                                "students take 5–15")
    depth_height: int = bounded(64, ge=1, le=480, unit="px", kind="physical",
                                note="the D435i's native 480 rows, which the intrinsics are "
                                     "scaled from")
    depth_width: int = bounded(112, ge=1, le=848, unit="px", kind="physical",
                               note="the D435i's native 848 columns, which the intrinsics "
                                    "are scaled from")
    depth_noise: bool = True
    degree: int = bounded(DEFAULT_PLAN.degree, **PLAN_DOMAINS["degree"])
    segments: int = bounded(DEFAULT_PLAN.segments, **PLAN_DOMAINS["segments"])
    segment_duration_s: float = bounded(DEFAULT_PLAN.segment_duration_s,
                                        **PLAN_DOMAINS["segment_duration_s"])
    yaw_rate_max: float = bounded(2.0, gt=0, le=35.0, unit="rad/s", kind="physical",
                                  note="a MEMS gyro's 2000 °/s range; the body rate is "
                                       "limited by the vehicle anyway")
    lookahead_s: float = bounded(1.0, gt=0, le=10.0, unit="s", kind="physical",
                                 note="10 s ahead is past the longest arena at the "
                                      "fixed-wing's top speed; past the plan's horizon "
                                      "(1.5 s by default) the aim is the plan's end")
    time_limit_factor: float = bounded(2.5, gt=0, le=1000.0, kind="computational",
                                       note="the log is allocated for the whole limit: "
                                            "1000 × the quadrotor's straight-line time is "
                                            "~1.3 M physics steps, ~160 MB")
    goal_tolerance_m: float | None = bounded(None, gt=0, le=100.0, unit="m",
                                             kind="physical",
                                             note="a success sphere past the longest arena's "
                                                  "100 m would hold the start")
    vehicle: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("planning_hz", "history", "depth_height", "depth_width"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"EpisodeConfig.{name} must be an integer, got {value!r}")
        check_domains(self)
        try:
            self.plan  # noqa: B018 (checks the plan's fields' types)
        except ValueError as err:
            raise ConfigError(f"EpisodeConfig.{err}") from None

    @property
    def plan(self) -> PlanSpec:
        """The plan's shape (M, m, T_s; H the default)."""
        return PlanSpec.of(self)


def constant_velocity_trajectory(basis: BezierBasis, position: np.ndarray,
                                 velocity: np.ndarray) -> PiecewiseBezier:
    """p(t) = position + velocity · t as a piecewise Bézier (exact: evenly spaced points)."""
    m, T_s = basis.degree, basis.segment_duration
    times = (np.arange(basis.num_segments)[:, None] + np.arange(m + 1)[None] / m) * T_s
    return PiecewiseBezier(position + times[..., None] * velocity, T_s)


class Episode:
    """One trial, stepped one planning interval at a time (used by ``run_episode`` and the
    Gymnasium environment, so both fly the same loop). ``conditions``: the world's wind,
    odometry error, latency and sensor degradation (:mod:`pilot.sim.conditions`; None:
    calm, today's trial)."""

    def __init__(self, arena: Arena, seed: int, platform: str | None = None,
                 config: EpisodeConfig | None = None,
                 conditions: Conditions | None = None) -> None:
        platform = platform or arena.platform
        if platform != arena.platform:
            raise ConfigError(f"arena {arena.name!r} is a {arena.platform} arena, not {platform}")
        self.arena, self.seed, self.platform = arena, int(seed), platform
        self.config = cfg = config or EpisodeConfig()
        self.vehicle: Vehicle = make_vehicle(platform, **cfg.vehicle)
        if self.vehicle.rate_hz % cfg.planning_hz:
            raise ConfigError(f"physics rate {self.vehicle.rate_hz} Hz is not divisible by the "
                              f"planning rate {cfg.planning_hz} Hz")
        self.steps_per_plan = self.vehicle.rate_hz // cfg.planning_hz
        self.conditions = world = conditions or Conditions()
        self.camera = DepthCamera.for_platform(platform, height=cfg.depth_height,
                                               width=cfg.depth_width)
        if world.dropout_scale != 1 or world.depth_noise_scale != 1:
            self.camera = DepthCamera.for_platform(
                platform, height=cfg.depth_height, width=cfg.depth_width,
                dropout=min(self.camera.dropout * world.dropout_scale, 0.99),
                disparity_noise_px=self.camera.disparity_noise_px * world.depth_noise_scale)
        self.basis = cfg.plan.basis(self.vehicle.plan_dim)
        # the third child is the disturbances' (the first two are as they were before it)
        noise_seq, planner_seq, self._world_seq = np.random.SeedSequence(self.seed).spawn(3)
        self._noise_rng = np.random.default_rng(noise_seq) if cfg.depth_noise else None
        self.planner_rng = np.random.default_rng(planner_seq)
        distance = float(np.linalg.norm(arena.goal - arena.start))
        self.time_limit_s = cfg.time_limit_factor * distance / self.vehicle.max_speed
        self.goal_tolerance_m = GOAL_TOLERANCE_M[platform] if cfg.goal_tolerance_m is None \
            else cfg.goal_tolerance_m
        self._lo, self._hi = arena.bounds.lo, arena.bounds.hi
        altitude = getattr(self.vehicle.config, "altitude_m", None)  # a fixed-wing flies level
        if altitude is not None and not self._lo[2] < altitude < self._hi[2]:
            raise ConfigError(f"the fixed-wing's altitude_m={altitude} lies outside the "
                              f"arena's height [{self._lo[2]:g}, {self._hi[2]:g}] m")
        #: the rigid quadrotor flies each interval in :func:`pilot.sim.flight.fly_rigid`
        self._rigid = isinstance(self.vehicle, Quadrotor) and self.vehicle.config.mode == "rigid"
        self.log: EpisodeLog | None = None
        #: wall time (s) spent rendering depth and stepping the vehicle since ``reset``
        self.render_s = self.physics_s = 0.0

    def context(self) -> EpisodeContext:
        v = self.vehicle
        return EpisodeContext(
            platform=self.platform, goal_w=self.arena.goal.copy(), bounds=self.arena.bounds,
            basis=self.basis, max_speed=v.max_speed, max_acceleration=v.max_acceleration,
            min_speed=getattr(v.config, "min_speed", 0.0),
            planning_period_s=1.0 / self.config.planning_hz, vehicle_radius_m=v.radius_m,
            rng=self.planner_rng)

    def reset(self) -> Observation:
        """Place the vehicle at the start (facing the goal unless the arena sets a start yaw,
        at rest unless it sets a start speed); return the first observation."""
        arena = self.arena
        self._yaw_ref = arena.start_heading
        state = self.vehicle.reset(arena.start, self._yaw_ref, arena.start_speed)
        capacity = math.ceil(self.time_limit_s * self.vehicle.rate_hz) + 2
        self.log = EpisodeLog.allocate(capacity, seed=self.seed, platform=self.platform,
                                       arena=arena.name, start=arena.start, goal=arena.goal,
                                       max_speed=self.vehicle.max_speed,
                                       max_acceleration=self.vehicle.max_acceleration,
                                       min_speed=self.vehicle.min_speed)
        self.log.record(0.0, state, np.zeros(3), self._clearance(state.position_w))
        self.outcome: str | None = None
        self._step = 0
        self.disturbances, self._estimate_step = None, -1
        if self.conditions.changed():
            self.disturbances = Disturbances(
                self.conditions, np.random.default_rng(self._world_seq), self.vehicle.dt,
                self.time_limit_s, self.vehicle.max_speed, float(arena.start[2]))
        #: the plan in effect (true frame) and the physics step its time counts from
        self._active = (constant_velocity_trajectory(
            self.basis, state.position_w[:self.basis.dim],
            state.velocity_w[:self.basis.dim]), 0)
        self.render_s = self.physics_s = 0.0
        frame = self._render(state)
        self._history = deque([frame] * self.config.history, maxlen=self.config.history)
        return self.observation()

    @property
    def done(self) -> bool:
        return self.outcome is not None

    @property
    def time_s(self) -> float:
        return self._step * self.vehicle.dt

    def advance(self, plan: Plan) -> Observation | None:
        """Fly one planning interval on ``plan``; the next observation, or None when the trial
        has ended (see ``outcome``). With latency (:mod:`pilot.sim.conditions`) the previous
        plan flies until this one takes effect, and the interval lasts as many planning
        ticks as the planner was busy."""
        if self.done:
            raise RuntimeError("the episode has ended; call reset()")
        trajectory = self._world_trajectory(plan)
        self.log.record_plan(self._step, plan)
        world = self.disturbances
        if world is not None and self.conditions.drifting:  # the estimate's frame → truth
            trajectory = PiecewiseBezier(world.to_true(
                trajectory.control_points.reshape(-1, self.basis.dim),
                self.vehicle.state.position_w).reshape(trajectory.control_points.shape),
                trajectory.basis.segment_duration)
        dt, sp = self.vehicle.dt, self.steps_per_plan
        delay = self._delay_steps(plan)
        ticks = max(1, math.ceil(delay / sp))
        p_ref, v_ref, a_ref, p_ahead = self._references(trajectory, np.arange(sp * ticks) * dt)
        if delay:  # the plan in effect until this one lands
            old, t0 = self._active
            before = self._references(old, (self._step - t0 + np.arange(delay)) * dt)
            p_ref, v_ref, a_ref, p_ahead = (np.concatenate([b, x[delay:]]) for b, x in
                                            zip(before, (p_ref, v_ref, a_ref, p_ahead),
                                                strict=True))
        self._active = (trajectory, self._step)
        wind = None
        if world is not None and self.conditions.windy:
            wind = world.wind((self._step + np.arange(sp * ticks)) * dt)
        row0 = self.log.recorded
        for tick in range(ticks):
            k = slice(tick * sp, (tick + 1) * sp)
            started = time.perf_counter()
            if self._rigid:
                external = np.zeros((sp, 3)) if wind is None else wind_drag(wind[k])
                self.outcome = self._fly_rigid(p_ref[k], v_ref[k], a_ref[k], p_ahead[k],
                                               external)
            else:
                self.outcome = self._fly_steps(p_ref[k], v_ref[k], a_ref[k], p_ahead[k],
                                               None if wind is None else wind[k])
            self.physics_s += time.perf_counter() - started
            if self.outcome:
                break
            if tick < ticks - 1:  # the camera runs on while the planner is busy
                self._history.append(self._frame())
        if world is not None:
            flown = np.diff(self.log.position[row0 - 1:self.log.recorded], axis=0)
            world.drift(float(np.linalg.norm(flown, axis=1).sum()))
        if self.outcome:
            self.log.finish(self.outcome)
            return None
        self._history.append(self._frame())
        return self.observation()

    def _references(self, trajectory: PiecewiseBezier, taus: np.ndarray) -> tuple:
        """(position, velocity, acceleration, aim point ``lookahead_s`` ahead) float[K, 3]
        of ``trajectory`` at its times ``taus`` (the fixed-wing's plane padded with its
        altitude and zeros)."""
        p_ref, v_ref, a_ref = (trajectory.derivative(taus, d) for d in range(3))
        p_ahead = trajectory.position(taus + self.config.lookahead_s)
        if self.basis.dim == 2:  # the fixed-wing plans in the plane at its altitude
            z = self.vehicle.state.position_w[2]
            p_ref, p_ahead = (np.column_stack([p, np.full(len(p), z)]) for p in (p_ref, p_ahead))
            v_ref, a_ref = (np.column_stack([x, np.zeros(len(x))]) for x in (v_ref, a_ref))
        return p_ref, v_ref, a_ref, p_ahead

    def _delay_steps(self, plan: Plan) -> int:
        """Physics steps from the observation until ``plan`` takes effect (0: at once)."""
        c = self.conditions
        latency_s = c.latency_s + c.latency_factor * plan.compute_s
        return math.ceil(latency_s / self.vehicle.dt - 1e-9) if latency_s > 0 else 0

    def _fly_steps(self, p_ref, v_ref, a_ref, p_ahead, wind) -> str | None:
        """One interval of a vehicle that steps in Python, logged and judged at each step;
        returns the outcome or None."""
        dt = self.vehicle.dt
        for k in range(len(p_ref)):
            state = self.vehicle.state
            yaw = self._yaw_rule(state.position_w, p_ahead[k], dt)
            state = self.vehicle.step(Reference(p_ref[k], v_ref[k], a_ref[k], p_ahead[k], yaw),
                                      None if wind is None else wind[k])
            self._step += 1
            clearance = self._clearance(state.position_w)
            self.log.record(self.time_s, state, a_ref[k], clearance,
                            float(np.linalg.norm(v_ref[k])))
            outcome = self._judge(state.position_w, clearance)
            if outcome:
                return outcome
        return None

    def _world_trajectory(self, plan: Plan) -> PiecewiseBezier:
        n = self.basis.dim
        if plan.trajectory is None:
            command = np.asarray(plan.velocity_command_w, dtype=float).reshape(-1)
            if command.shape != (n,) or not np.all(np.isfinite(command)):
                raise ConfigError(f"velocity command must be {n} finite numbers, got {command}")
            return constant_velocity_trajectory(self.basis, self._estimated()[0][:n], command)
        if plan.trajectory.basis.dim != n:
            raise ConfigError(f"a {self.platform} plan has {n} dimensions, got "
                              f"{plan.trajectory.basis.dim}")
        return plan.trajectory

    def _yaw_rule(self, position_w: np.ndarray, ahead_w: np.ndarray, dt: float) -> float:
        """Aim at the planned position ``lookahead_s`` ahead, at most ``yaw_rate_max``."""
        self._yaw_ref = flight.yaw_rule(self._yaw_ref, ahead_w[0] - position_w[0],
                                        ahead_w[1] - position_w[1],
                                        self.config.yaw_rate_max * dt)
        return self._yaw_ref

    def _fly_rigid(self, p_ref: np.ndarray, v_ref: np.ndarray, a_ref: np.ndarray,
                   p_ahead: np.ndarray, external: np.ndarray) -> str | None:
        """One interval of the rigid quadrotor in one kernel call (the Python loop's steps,
        logged and judged alike); returns the outcome or None."""
        log = self.log
        room = len(log.t) - log.recorded  # the time limit ends the trial within it
        if room <= 0:
            raise RuntimeError("the episode log is full before the time limit")
        p_ref, v_ref, a_ref, p_ahead, external = (x[:room] for x in (p_ref, v_ref, a_ref,
                                                                     p_ahead, external))
        yaw = np.array([self._yaw_ref])
        kinds, params, _, _ = self.arena.packed
        steps, code = flight.fly_rigid(
            *self.vehicle.rigid_arrays, yaw, self.vehicle.constants, p_ref, v_ref, a_ref,
            p_ahead, np.ascontiguousarray(external), self.config.yaw_rate_max * self.vehicle.dt,
            kinds, params, self._lo, self._hi, self.arena.goal, self.goal_tolerance_m,
            self.vehicle.radius_m, self.time_limit_s, self._step, log.t, log.position, log.velocity,
            log.acceleration, log.acceleration_cmd, log.yaw, log.clearance, log.recorded)
        self._yaw_ref = float(yaw[0])
        self._step += steps
        log.count_recorded(steps, np.linalg.norm(v_ref[:steps], axis=1))
        return flight.OUTCOMES[code]

    def _clearance(self, position_w: np.ndarray) -> float:
        return float(self.arena.sdf(position_w)[0])

    def _judge(self, position_w: np.ndarray, clearance: float) -> str | None:
        if clearance < self.vehicle.radius_m:
            return "collision"
        if np.any(position_w < self._lo) or np.any(position_w > self._hi):
            return "out_of_bounds"
        if np.linalg.norm(position_w - self.arena.goal) <= self.goal_tolerance_m:
            return "success"
        if self.time_s >= self.time_limit_s:
            return "timeout"
        return None

    def _render(self, state) -> np.ndarray:
        started = time.perf_counter()
        frame = self.camera.render(self.arena, state.position_w, state.rotation_wb,
                                   self._noise_rng)
        self.render_s += time.perf_counter() - started
        return frame

    def _frame(self) -> np.ndarray:
        """The frame the camera delivers now: a new render, or the last one again when
        the conditions lose it (rendered either way, so the noise draws stay aligned)."""
        frame = self._render(self.vehicle.state)
        if self.disturbances is not None and self.disturbances.frame_lost():
            return self._history[-1]
        return frame

    def _estimated(self) -> tuple[np.ndarray, ...]:
        """What the odometry says now: (position, rotation_wb, velocity, acceleration) in
        the world frame; the truth unless the conditions drift (their white noise drawn
        once per physics step, so that asking again changes nothing)."""
        state = self.vehicle.state
        world = self.disturbances
        if world is None or not self.conditions.drifting:
            return state.position_w, state.rotation_wb, state.velocity_w, state.acceleration_w
        if self._estimate_step != self._step:
            self._estimate_step = self._step
            self._estimate = world.estimate(state.position_w, state.rotation_wb,
                                            state.velocity_w, state.acceleration_w)
        return self._estimate

    def observation(self) -> Observation:
        """The observation of the current state with the current depth history (the
        odometry's estimate of the state, :meth:`_estimated`)."""
        position_w, rotation_wb, velocity_w, acceleration_w = self._estimated()
        r_bw = rotation_wb.T
        return Observation(
            time_s=self.time_s, depth_m=np.stack(self._history),
            velocity_b=r_bw @ velocity_w, acceleration_b=r_bw @ acceleration_w,
            goal_b=r_bw @ (self.arena.goal - position_w),
            position_w=position_w, rotation_wb=rotation_wb)


def run_episode(planner: Planner, arena: Arena, seed: int, platform: str | None = None,
                config: EpisodeConfig | None = None,
                conditions: Conditions | None = None) -> EpisodeLog:
    """Fly one trial of ``planner`` in ``arena``; ``seed`` drives the sensor noise, the
    planner's generator and the conditions' draws. Returns the episode log."""
    episode = Episode(arena, seed, platform, config, conditions)
    observation = episode.reset()
    planner.reset(episode.context())
    privileged = arena if planner.needs_privileged else None
    while observation is not None:
        start = time.perf_counter()
        plan = planner.plan(observation, privileged)
        plan.compute_s = time.perf_counter() - start
        observation = episode.advance(plan)
    episode.log.planner = getattr(planner, "name", type(planner).__name__)
    return episode.log


def typed_options(config: Any) -> None:
    """Coerce a frozen job config's ``planner_options`` and ``episode.vehicle`` to their
    types in place (``KEY=VALUE`` strings from the command line), so that a bad one fails
    before anything runs and the saved config holds typed values."""
    if not isinstance(config.episode, EpisodeConfig):
        raise ConfigError(f"episode must be a mapping of EpisodeConfig fields, got "
                          f"{config.episode!r:.60}")
    if not isinstance(config.planner_options, dict):
        raise ConfigError(f"planner_options must be a mapping, got "
                          f"{config.planner_options!r:.60}")
    planner = planner_class(config.planner)
    options = coerce_options(planner.options_type, config.planner_options,
                             f"planner {config.planner!r}")
    vehicle = vehicle_options(config.platform, config.episode.vehicle)
    object.__setattr__(config, "planner_options", options)
    object.__setattr__(config, "episode", replace(config.episode, vehicle=vehicle))
