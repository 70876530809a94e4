"""``ego``: an EGO-Planner-style planner (Zhou et al., RA-L 2021) that sees only what the
student sees and builds its own map.

Each ``plan`` call (10 Hz) does what upstream's ROS nodes do in 0.1 s
(docs/baselines.md): integrate the newest depth frame into the :class:`VoxelMap`
(EGO preset), run the trajectory's collision check (upstream: 20 Hz), then tick the replan
FSM up to ``fsm_ticks`` times (upstream: 100 Hz) — GEN_NEW_TRAJ, REPLAN_TRAJ, EXEC_TRAJ,
EMERGENCY_STOP — and return the current B-spline re-timed to "now" as the harness's
:class:`Plan`. The collision check runs before the FSM, so that a hit found in this frame
is answered in this call (upstream's two timers interleave within the same 0.1 s).

Replanning (``rebound_replan``): a local target ``planning_horizon_m`` ahead on a straight
global reference (a trapezoidal speed profile stands in for upstream's min-snap: only its
positions and its velocity at the target are used), an initial path (a quintic from the
start state, or a random-midpoint two-piece one after a failure, or the previous spline
extended by a quintic), its B-spline, the {p, v} pairs from A*, the rebound optimisation,
and, where the result breaks the limits, EGO's time re-allocation and refinement
(:mod:`pilot.baselines.ego.optimizer`). A replan starts from the current spline's state,
not odometry, as upstream (``start_from_odometry`` changes that).

Harness adaptations, each a departure from upstream: per-axis limits are the vehicle's norm
limits (so ‖v‖ may reach √3 × ``max_speed`` on a diagonal; ``strict_limits`` divides by √3);
A* stops after an expansion cap, not a 0.2 s timer; when a spline runs out short of the goal
(upstream: WAIT_TARGET until a new goal is sent) the goal is sent again; the random
polynomial init draws from the trial's seeded generator. Nothing here reads the clock: the
FSM runs on ``observation.time_s``, so a seed replays exactly.

``Plan.info``: ``map_s``, ``search_s`` (A*), ``optimize_s`` (the rest of replanning),
``retime_s`` (s), ``state`` and ``events``, counted by the episode log: why a replan was
asked for (``replan_progress``: 1.5 m along the spline; ``replan_collision``: the check
found the spline in an obstacle), each ``replan_attempt`` and ``replan_failed``,
``emergency_stop`` (a hit under 1 s ahead that no replan avoided), ``astar_failed`` and
``goal_resent``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from pilot.baselines.camera import camera_model
from pilot.baselines.ego import bspline
from pilot.baselines.ego.astar import AStar
from pilot.baselines.ego.optimizer import (
    CLEARANCE_NOTE,
    WEIGHT_NOTE,
    ControlPoints,
    ReboundOptimizer,
    Weights,
    one_blas_thread,
)
from pilot.baselines.ego.paths import GlobalReference, polynomial_samples, previous_samples
from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.bezier import PiecewiseBezier
from pilot.mapping.voxel import EGO_MAP, VoxelMap
from pilot.planners.base import EpisodeContext, Observation, Plan, Planner

GEN_NEW, REPLAN, EXEC, EMERGENCY, WAIT = "gen_new", "replan", "exec", "emergency", "wait"
RETIME_STEP_S = 0.02
COLLISION_STEP_S = 0.01
_FASTEST = "no quadrotor here flies faster (the vehicle's max_speed: 3 m/s, at most 20)"
_HARDEST = "~5 g, the most a racing quadrotor sustains (the vehicle's max_acceleration: 4)"
_FLIGHT = "no flight here is longer (the quadrotor's arenas are 24 × 16 m, 20 m start to goal)"
_INFLATION = ("0.5 m a side at the map's 0.1 m voxels, over 3× the vehicle's 0.15 m radius: the "
              "arenas' 1.3 m openings close")
_UPDATES = ("one 10 Hz frame standing for 10 of upstream's 20 Hz updates: beyond, one frame "
            "saturates the log-odds clamp")


@dataclass(frozen=True)
class EgoConfig:
    """The planner's parameters: upstream's ``advanced_param.xml`` defaults.

    Attributes:
        max_vel, max_acc: per-axis limits (m/s, m/s²); None: the vehicle's.
        strict_limits: divide the per-axis limits by √3 so the norms stay within them.
        planning_horizon_m, control_point_distance_m, feasibility_tolerance: the manager's.
        lambda_smooth, lambda_collision, lambda_feasibility, lambda_fitness, dist0_m: the
            optimiser's weights and clearance.
        replan_distance_m, no_replan_distance_m, emergency_time_s: the FSM's
            ``thresh_replan``, ``thresh_no_replan`` and ``emergency_time``.
        fsm_ticks: FSM ticks per ``plan`` call (100 Hz upstream ÷ 10 Hz planning).
        replans_per_call: ``rebound_replan`` attempts one call may make before the FSM rests
            until the next call: the deterministic stand-in for upstream's real time, where
            each attempt takes milliseconds (a failing one, its A* at the cap, tens) while
            the vehicle flies on, so 0.1 s holds a few, not the 30 of 10 ticks × 3 inits.
        astar_pool, astar_max_expansions: the A* node pool (a side) and the expansion cap
            that replaces upstream's 0.2 s timer (50 000 ≈ 15 ms here; a search that fails
            in front of a wall wider than the camera sees stops at the cap, and the rebound
            loop repeats it up to 20 times).
        inflation_voxels, updates_per_frame: the map (EGO preset otherwise).
        start_from_odometry: start each replan from odometry instead of the current spline.
    """

    max_vel: float | None = bounded(None, gt=0, le=20, unit="m/s", note=_FASTEST)
    max_acc: float | None = bounded(None, gt=0, le=50, unit="m/s²", note=_HARDEST)
    strict_limits: bool = False
    planning_horizon_m: float = bounded(
        7.5, ge=1, le=50, unit="m",
        note="from beyond the vehicle's stopping distance (1.1 m at 3 m/s, 4 m/s²; a target "
             "under 0.2 m away fails) to beyond the 20 m flights of the 24 × 16 m arenas")
    control_point_distance_m: float = bounded(
        0.4, ge=0.05, le=2, unit="m", kind="computational",
        note="the optimiser's variables are the control points, horizon ÷ spacing (150 at "
             "0.05 m); beyond 2 m the control polygon cuts past the 1.3 m openings")
    feasibility_tolerance: float = bounded(
        0.05, ge=0, le=0.5, note="a fraction of the limits: beyond 50 % a spline flies far "
                                 "past the vehicle's speed and acceleration unrefined")
    lambda_smooth: float = bounded(1.0, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    lambda_collision: float = bounded(0.5, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    lambda_feasibility: float = bounded(0.1, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    lambda_fitness: float = bounded(1.0, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    dist0_m: float = bounded(0.5, gt=0, le=2, unit="m", note=CLEARANCE_NOTE)
    replan_distance_m: float = bounded(1.5, gt=0, le=50, unit="m", note=_FLIGHT)
    no_replan_distance_m: float = bounded(2.0, gt=0, le=50, unit="m", note=_FLIGHT)
    emergency_time_s: float = bounded(
        1.0, gt=0, le=10, unit="s",
        note="longer than a spline here lasts (its horizon at the vehicle's speed: 2.5 s)")
    fsm_ticks: int = bounded(
        10, ge=1, le=100, kind="computational",
        note="ticks of one 0.1 s call: 100 is the FSM at 1 kHz, 10 × upstream's 100 Hz")
    replans_per_call: int = bounded(
        2, ge=1, le=30, kind="computational",
        note="each attempt may run 20 A* searches at the cap (≈ 0.3 s); 30 is every init of "
             "10 ticks")
    astar_pool: int = bounded(
        100, ge=8, le=300, unit="nodes a side", kind="computational",
        note="40 B a node × pool³, allocated per planner: 300 is 1.1 GB (100: 40 MB)")
    astar_max_expansions: int = bounded(
        50_000, ge=1, le=1_000_000, kind="computational",
        note="≈ 0.3 s a search at 10⁶ (50 000 ≈ 15 ms), which the rebound loop repeats up to "
             "20 times a replan")
    inflation_voxels: int = bounded(1, ge=0, le=5, unit="voxels", note=_INFLATION)
    updates_per_frame: int = bounded(2, ge=1, le=10, note=_UPDATES)
    start_from_odometry: bool = False

    def __post_init__(self) -> None:
        check_domains(self)


@dataclass
class Spline:
    """The executing trajectory: control points float[N, 3], interval dt (s), start time
    (s, trial time)."""

    points: np.ndarray
    dt: float
    t0: float

    @property
    def duration(self) -> float:
        return bspline.duration(self.points, self.dt)

    def at(self, t: float, order: int = 0) -> np.ndarray:
        """float[3] the ``order``-th derivative ``t`` s after the spline's start."""
        return bspline.evaluate(self.points, self.dt, np.array([t]), order)[0]


class EgoPlanner(Planner):
    """The EGO-Planner-style baseline (non-privileged: depth and odometry only)."""

    name = "ego"
    options_type = EgoConfig

    def __init__(self, **options) -> None:
        self.config = EgoConfig(**options)

    def reset(self, context: EpisodeContext) -> None:
        if context.platform != "quadrotor":
            raise ConfigError(f"ego flies the quadrotor only, not the {context.platform}")
        super().reset(context)
        cfg = self.config
        scale = 1 / math.sqrt(3) if cfg.strict_limits else 1.0
        self.max_vel = (cfg.max_vel or context.max_speed) * scale
        self.max_acc = (cfg.max_acc or context.max_acceleration) * scale
        self.weights = Weights(cfg.lambda_smooth, cfg.lambda_collision, cfg.lambda_feasibility,
                               cfg.lambda_fitness, cfg.dist0_m)
        self.map: VoxelMap | None = None
        self.optimizer: ReboundOptimizer | None = None
        self.spline: Spline | None = None
        self.reference: GlobalReference | None = None
        self.state, self.same_state_calls = GEN_NEW, 1
        self.first_call = True
        self.force_polynomial = False
        self.failures = 0
        self.escape_emergency = False
        self.last_progress_s = 0.0
        self.local_target = context.goal_w.copy()
        self._retime = _retime_maps(context.basis)

    # -- the map -------------------------------------------------------------------------
    def _build_map(self, depth_shape: tuple[int, int]) -> None:
        model = camera_model(self.context.platform, depth_shape)
        config = EGO_MAP.replace(inflation_voxels=(self.config.inflation_voxels,) * 3,
                                 updates_per_frame=self.config.updates_per_frame)
        bounds = self.context.bounds
        self.map = VoxelMap(bounds.lo, bounds.hi, model, config)
        self.optimizer = ReboundOptimizer(self.map, self.max_vel, self.max_acc, self.weights,
                                          AStar(self.config.astar_pool,
                                                self.config.astar_max_expansions))

    # -- the FSM -------------------------------------------------------------------------
    def plan(self, observation: Observation, privileged=None) -> Plan:
        with one_blas_thread():
            return self._plan(observation)

    def _plan(self, observation: Observation) -> Plan:
        started = time.perf_counter()
        depth = observation.depth_m[-1]
        nonfinite = int(np.count_nonzero(~np.isfinite(depth)))
        if self.map is None:
            self._build_map(depth.shape)
        self.map.integrate(depth, observation.position_w, observation.rotation_wb)
        map_s = time.perf_counter() - started
        self._events: list[str] = []
        self.optimizer.search_s = 0.0
        self._attempts = 0
        failures_before = self.optimizer.stats["astar_failures"]
        now = observation.time_s
        odom_p, odom_v = observation.position_w.copy(), observation.velocity_w
        if self.reference is None:
            self.reference = GlobalReference(odom_p, self.context.goal_w, self.max_vel,
                                             self.max_acc)
        replan_started = time.perf_counter()
        self._check_collision(now)
        for _ in range(self.config.fsm_ticks):
            resting = self.state in (GEN_NEW, REPLAN) and \
                self._attempts >= self.config.replans_per_call
            if resting or not self._tick(now, odom_p, odom_v):
                break
        replan_s = time.perf_counter() - replan_started
        retime_started = time.perf_counter()
        trajectory = self._plan_trajectory(now, odom_p)
        retime_s = time.perf_counter() - retime_started
        search_s = self.optimizer.search_s
        self._events += ["astar_failed"] * (self.optimizer.stats["astar_failures"]
                                            - failures_before)
        return Plan(trajectory=trajectory, info={
            "map_s": map_s, "search_s": search_s, "optimize_s": replan_s - search_s,
            "retime_s": retime_s, "state": self.state, "events": self._events,
            "nonfinite_pixels": nonfinite})

    def _set_state(self, state: str) -> None:
        self.same_state_calls = self.same_state_calls + 1 if state == self.state else 1
        if state == EMERGENCY and self.state != EMERGENCY:
            self.escape_emergency = True
        self.state = state

    def _tick(self, now: float, odom_p: np.ndarray, odom_v: np.ndarray) -> bool:
        """One FSM tick; False when the FSM rests until the next call."""
        if self.state == GEN_NEW:
            random_init = self.same_state_calls > 1
            ok = self._rebound_replan(odom_p, odom_v, np.zeros(3), now, True, random_init)
            self._set_state(EXEC if ok else GEN_NEW)
            return True
        if self.state == REPLAN:
            self._set_state(EXEC if self._plan_from_current(now, odom_p, odom_v) else REPLAN)
            return True
        if self.state == EXEC:
            spline = self.spline
            t_cur = min(now - spline.t0, spline.duration)
            position = spline.at(t_cur)
            if t_cur > spline.duration - 1e-2:
                self._set_state(WAIT)
                return True
            if np.linalg.norm(self.context.goal_w - position) < self.config.no_replan_distance_m:
                return False
            if np.linalg.norm(spline.at(0.0) - position) < self.config.replan_distance_m:
                return False
            self._events.append("replan_progress")
            self._set_state(REPLAN)
            return True
        if self.state == EMERGENCY:
            if self.escape_emergency:
                self.spline = Spline(np.repeat(odom_p[None], 6, axis=0), 1.0, now)
                self._events.append("emergency_stop")
            elif np.linalg.norm(odom_v) < 0.1:
                self._set_state(GEN_NEW)
                self.escape_emergency = False
                return True
            self.escape_emergency = False
            return False
        # WAIT: the spline ended; where it ended short of the goal, send the goal again
        if self.spline is not None and np.linalg.norm(
                self.context.goal_w - self.spline.at(self.spline.duration)) > 0.5:
            self._events.append("goal_resent")
            self.reference = GlobalReference(odom_p, self.context.goal_w, self.max_vel,
                                             self.max_acc)
            self.last_progress_s = 0.0
            self._set_state(GEN_NEW)
            return True
        return False

    def _check_collision(self, now: float) -> None:
        """Upstream's ``checkCollisionCallback`` on the executing spline."""
        spline = self.spline
        if spline is None or self.state == WAIT:
            return
        t_cur = now - spline.t0
        t_23 = spline.duration * 2 / 3
        end = t_23 if t_cur < t_23 else spline.duration
        times = np.arange(t_cur, end, COLLISION_STEP_S)
        if not len(times):
            return
        hit = self.map.is_inflated(bspline.evaluate(spline.points, spline.dt, times))
        if not hit.any():
            return
        hit_t = float(times[np.argmax(hit)])
        self._events.append("replan_collision")
        if self._plan_from_current(now, None, None):
            self._set_state(EXEC)
        elif hit_t - t_cur < self.config.emergency_time_s:
            self._set_state(EMERGENCY)
        else:
            self._set_state(REPLAN)

    def _plan_from_current(self, now: float, odom_p, odom_v) -> bool:
        """``planFromCurrentTraj``: start from the spline's state now (or odometry), trying
        the previous-trajectory, the polynomial and the random polynomial inits in turn."""
        spline = self.spline
        t_cur = now - spline.t0
        if self.config.start_from_odometry and odom_p is not None:
            start = (odom_p, odom_v, np.zeros(3))
        else:
            start = (spline.at(t_cur), spline.at(t_cur, 1), spline.at(t_cur, 2))
        for poly, random_init in ((False, False), (True, False), (True, True)):
            if self._attempts >= self.config.replans_per_call:
                return False
            if self._rebound_replan(*start, now, poly, random_init):
                return True
        return False

    # -- one replan ----------------------------------------------------------------------
    def _target(self, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``getLocalTarget``: the first reference point ``planning_horizon_m`` from the
        start (or the goal), and the velocity to arrive with."""
        ref, horizon = self.reference, self.config.planning_horizon_m
        step = horizon / 20 / self.max_vel
        dist_min, dist_min_t = 9999.0, 0.0
        t = self.last_progress_s
        found = False
        while t < ref.duration:
            position = ref.position(t)
            dist = float(np.linalg.norm(position - start))
            if t < self.last_progress_s + 1e-5 and dist > horizon:
                break  # upstream's "last_progress_time_ ERROR": keep the last target
            if dist < dist_min:
                dist_min, dist_min_t = dist, t
            if dist >= horizon:
                self.local_target, self.last_progress_s, found = position, dist_min_t, True
                break
            t += step
        if not found and t >= ref.duration:
            self.local_target = self.context.goal_w.copy()
        goal = self.context.goal_w
        if np.linalg.norm(goal - self.local_target) < self.max_vel**2 / (2 * self.max_acc):
            return self.local_target, np.zeros(3)
        return self.local_target, ref.velocity(t)

    def _rebound_replan(self, p0, v0, a0, now: float, polynomial: bool,
                        random_init: bool) -> bool:
        """``reboundReplan``: initial path → B-spline → rebound optimisation → (time
        re-allocation and refinement if infeasible). True: ``self.spline`` is the new one."""
        target, target_vel = self._target(p0)
        self._events.append("replan_attempt")
        self._attempts += 1
        if np.linalg.norm(p0 - target) < 0.2:
            self.failures += 1
            self._events.append("replan_failed")
            return False
        ts = self.config.control_point_distance_m / self.max_vel * 1.2
        while True:
            if self.first_call or polynomial or self.force_polynomial or self.spline is None:
                self.first_call = self.force_polynomial = False
                samples, derivatives, ts = polynomial_samples(
                    p0, v0, a0, target, target_vel, self.max_vel, self.max_acc,
                    self.config.control_point_distance_m, ts,
                    self.context.rng if random_init else None, self.failures)
                break
            samples, derivatives = previous_samples(
                self.spline.points, self.spline.dt, now - self.spline.t0, target, target_vel,
                self.max_vel, self.config.control_point_distance_m, ts)
            horizon_points = self.config.planning_horizon_m / self.config.control_point_distance_m
            if samples is not None and len(samples) <= horizon_points * 3:
                break
            if samples is None:
                self.failures += 1
                self._events.append("replan_failed")
                return False
            self.force_polynomial = True
        cps = ControlPoints(bspline.parameterize(ts, samples, derivatives))
        self.optimizer.init_control_points(cps)
        ok = self.optimizer.rebound_optimize(cps, ts)
        points, dt = cps.points, ts
        if ok:
            feasible, ratio = bspline.feasibility(points, dt, self.max_vel, self.max_acc,
                                                  self.config.feasibility_tolerance)
            if not feasible:
                stretched, dt, reference = bspline.reparameterize(points, dt, ratio, derivatives)
                points, ok = self.optimizer.refine_optimize(stretched, dt, reference)
        if not ok:
            self.failures += 1
            self._events.append("replan_failed")
            return False
        self.spline = Spline(points.copy(), dt, now)
        self.failures = 0
        return True

    # -- the harness's Plan --------------------------------------------------------------
    def _plan_trajectory(self, now: float, odom_p: np.ndarray) -> PiecewiseBezier:
        """The spline from now, in the harness basis: p, v, a at t = 0 pinned exactly, the
        positions over the horizon fitted (least squares) every 20 ms; at rest at the odometry
        position before the first spline."""
        basis = self.context.basis
        pin, fit, times = self._retime
        if self.spline is None:
            state = np.stack([odom_p, np.zeros(3), np.zeros(3)])
            samples = np.repeat(odom_p[None], len(times), axis=0)
        else:
            s = self.spline
            t_cur = now - s.t0
            state = np.stack([s.at(t_cur, d) for d in range(3)])
            samples = bspline.evaluate(s.points, s.dt, t_cur + times)
        points = pin @ state + fit @ samples  # [M(m+1), 3]
        return PiecewiseBezier(points.reshape(basis.shape), basis.segment_duration)


def _retime_maps(basis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear maps of the equality-constrained fit: control points (one coordinate)
    = ``pin`` @ (p0, v0, a0) + ``fit`` @ positions at ``times`` (0 … horizon every 20 ms),
    with C² junctions."""
    times = np.arange(0.0, basis.horizon + 1e-9, RETIME_STEP_S)
    a_c, _ = basis.continuity_map(np.zeros(basis.dim), np.zeros(basis.dim), np.zeros(basis.dim))
    scalar = a_c[::basis.dim, ::basis.dim]  # the constraints of one coordinate
    sampling = basis.scalar_sampling_matrix(times)
    # U = A⁺ c + N z; c = (p0, v0, a0, 0, …); z fits the samples
    pinv = np.linalg.pinv(scalar)
    _, sv, vt = np.linalg.svd(scalar)
    null = vt[np.sum(sv > 1e-10):].T
    fit_null = np.linalg.pinv(sampling @ null)
    project = np.eye(len(pinv)) - null @ fit_null @ sampling
    pin = project @ pinv[:, :3]
    fit = null @ fit_null
    return pin, fit, times
