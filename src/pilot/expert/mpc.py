"""The privileged MPC expert (paper §III-B): ``pilot.planners.make("expert")``.

At every planning step it solves the QP of :mod:`pilot.expert.qp` in the world frame
(n = 3 for the quadrotor; n = 2, the horizontal plane at its altitude, for the fixed-wing):

1. the previous plan, shifted by the time elapsed, gives the warm start (primal and, shifted
   one sample, the duals), the linearisation points p̄_i of the obstacle constraints, the
   initial velocity and acceleration (projected into the bounds, so that the control points
   the initial state fixes stay feasible) and, with a minimum speed, the headings;
2. the privileged surface point cloud (``point_spacing_m``; for the fixed-wing the slice at
   its altitude) within ``perception_range_m`` of the vehicle gives the half-spaces
   n_ikᵀ(p − p_o) ≥ d_s − σ with n_ik = (p̄_i − p_o)/‖p̄_i − p_o‖: the ``nearest_k`` points
   nearest each p̄_i (``obstacle_points="nearest"``) or all of them (``"all"``, less those
   that provably cannot bind: :meth:`MPCExpert._can_bind`); with ``knowledge="seen"`` only
   the points the episode's depth frames have shown (:mod:`pilot.expert.seen`), and the
   guide of step 3 is searched in what they show;
3. the goal of J_g is the guide's local goal (:mod:`pilot.expert.guide`), or the goal; for
   the fixed-wing (``guide_speed_m_s``) one goal per sample time, the guide's point
   ``guide_speed_m_s × t_i`` ahead, so the plan tracks its flyable guide in time;
4. OSQP updates and warm-starts the fixed-pattern problem. If it does not solve (or returns
   non-finite values) the plan is a fallback — the quadrotor brakes to a stop at the
   horizon with constant deceleration ‖v0‖/T_h, the fixed-wing holds its heading at its
   speed — flagged ``info["fallback"]`` and counted by the episode log.

Each plan's ``info["constraints"]`` holds what the student's constraint loss needs: the
half-spaces and the dynamic bounds (:class:`ExpertConstraints`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from pilot.errors import ConfigError
from pilot.expert.config import MPCExpertConfig, check_overrides
from pilot.expert.guide import ClearanceMap, GuideFollower, curvature_bounded_path, grid_path
from pilot.expert.qp import ExpertQP
from pilot.expert.seen import SeenSurface, blocks
from pilot.geometry.bezier import PiecewiseBezier, fit_positions
from pilot.geometry.polytope import inner_polytope, largest_step, project_into
from pilot.planners.base import EpisodeContext, Observation, Plan, Planner
from pilot.sensors.depth import DepthCamera
from pilot.world import Arena

#: :meth:`MPCExpert.label` searches the guide again beyond this distance from it (m)
GUIDE_RESEARCH_M = 1.0
#: the guide's narrowest retry keeps the vehicle radius plus this (m)
GUIDE_FLOOR_MARGIN_M = 0.05
#: the final clearance check (``clearance_check_m``): samples over the horizon, re-solves
CHECK_SAMPLES, CHECK_ROUNDS = 60, 2


def slot_capacity(counts: np.ndarray) -> np.ndarray:
    """Obstacle slots per sample of a rebuilt ``all``-mode QP: int[H], the points that can
    bind at each sample now (at least one). An unused slot is an inactive row that costs
    every ADMM iteration as much as a used one, so the QP is sized exactly and rebuilt when
    a sample needs more: a third less wall time per step than 30 % + 8 slots of headroom,
    for 3–4 times the rebuilds (``benchmarks/bench_expert.py``)."""
    return np.maximum(counts, 1)


@dataclass(frozen=True)
class ExpertConstraints:
    """One step's constraints, world frame.

    Attributes:
        sample_times: float[H] s after the planning time.
        normals: float[H, K, n] unit normals (zero rows: unused slots).
        offsets: float[H, K]: the constraint is normalsᵀ p(t_i) ≥ offsets (m; −inf unused).
        velocity_normals, acceleration_normals: float[F, n] facet normals of the polytopes.
        velocity_bound, acceleration_bound: float[F] their right-hand sides (m/s, m/s²).
        min_speed: lower speed bound along ``headings`` (m/s; 0: none).
        headings: float[J, n] per free velocity control point, or None.
    """

    sample_times: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    velocity_normals: np.ndarray
    velocity_bound: np.ndarray
    acceleration_normals: np.ndarray
    acceleration_bound: np.ndarray
    min_speed: float
    headings: np.ndarray | None


class MPCExpert(Planner):
    """The privileged MPC expert; options are :class:`MPCExpertConfig` fields."""

    name = "expert"
    needs_privileged = True
    options_type = MPCExpertConfig

    def __init__(self, **options) -> None:
        check_overrides(options)
        MPCExpertConfig(**options)  # validate values now
        self.options = options

    def reset(self, context: EpisodeContext) -> None:
        super().reset(context)
        cfg = self.config = MPCExpertConfig.for_platform(context.platform, **self.options)
        if cfg.knowledge == "seen" and context.basis.dim != 3:
            raise ConfigError("knowledge='seen' is implemented for the quadrotor only")
        basis = context.basis
        self.dim = n = basis.dim
        self.sample_times = np.arange(1, cfg.horizon_samples + 1) * (
            basis.horizon / cfg.horizon_samples)
        normals, bounds = inner_polytope(n, cfg.polytope_directions, cfg.vertical_fraction)
        self.velocity_normals = self.acceleration_normals = normals
        self.velocity_bound = context.max_speed * bounds  # float[F], per facet
        self.acceleration_bound = context.max_acceleration * bounds
        self.min_speed = context.min_speed
        self._fit_times = np.linspace(0.0, basis.horizon, 4 * basis.num_points)
        #: the final clearance check's rows (``clearance_check_m``): positions over the horizon,
        #: and at the sample times
        self._check_sampling = basis.scalar_sampling_matrix(
            np.linspace(0.0, basis.horizon, CHECK_SAMPLES + 1), 0)
        self._sample_rows = basis.scalar_sampling_matrix(self.sample_times, 0)
        self._qp: ExpertQP | None = None
        self._arena: Arena | None = None
        self._previous: tuple[PiecewiseBezier, float, np.ndarray] | None = None
        self._from_observation = False

    # --- per-trial preparation -------------------------------------------------------
    def _prepare(self, arena: Arena, observation: Observation) -> None:
        cfg, n, ctx = self.config, self.dim, self.context
        position = observation.position_w
        spacing = cfg.spacing_m(ctx.platform)
        cloud = arena.surface_points(spacing)
        self.altitude = float(position[2])
        if n == 2:  # the fixed-wing meets only the slice at its altitude
            cloud = cloud[np.abs(cloud[:, 2] - self.altitude) <= spacing / 2, :2]
        self.scene: Arena | SeenSurface = arena
        if cfg.knowledge == "seen":  # nothing is known before the first frame
            height, width = observation.depth_m.shape[-2:]
            camera = DepthCamera.for_platform(ctx.platform, height=height, width=width)
            self.scene = SeenSurface(cloud, arena.bounds, camera, spacing)
            cloud = cloud[:0]
        self.cloud = cloud
        self.tree = cKDTree(cloud) if len(cloud) else None
        self._search_guide(self.scene, position, observation.velocity_w)
        margin = cfg.bounds_margin_m
        self.bounds_lo = arena.bounds.lo[:n] + margin
        self.bounds_hi = arena.bounds.hi[:n] - margin
        self._arena = arena
        if cfg.obstacle_points == "nearest":
            self._build_qp(cfg.nearest_k)

    def _narrower_clearances(self) -> tuple[float, ...]:
        """The guide's clearances after ``guide_clearance_m`` where no path keeps it: ¾ and
        ½ of it, never below the vehicle radius + ``GUIDE_FLOOR_MARGIN_M`` (a doorway
        narrower than twice the guide's clearance would otherwise leave only the straight
        line to the goal, through the wall beside it)."""
        c = self.config.guide_clearance_m
        floor = self.context.vehicle_radius_m + GUIDE_FLOOR_MARGIN_M
        return tuple(v for v in dict.fromkeys(max(floor, c * f) for f in (0.75, 0.5)) if v < c)

    def _search_guide(self, arena: Arena | SeenSurface, position: np.ndarray,
                      velocity: np.ndarray) -> None:
        """The guide from ``position`` to the goal (:mod:`pilot.expert.guide`) in ``arena``
        (or, ``knowledge="seen"``, in what has been seen of it)."""
        cfg, n, ctx = self.config, self.dim, self.context
        waypoints = None
        if cfg.guide == "curvature" and n == 2:
            waypoints = self._curvature_guide(arena, position, velocity)
        if waypoints is None and cfg.guide != "none":
            waypoints = grid_path(arena, position, ctx.goal_w, n, cfg.guide_resolution_m,
                                  cfg.guide_clearance_m, cfg.guide_preferred_clearance_m,
                                  plane_z=self.altitude, forward_only=self.min_speed > 0,
                                  margin=cfg.bounds_margin_m + cfg.guide_margin_m,
                                  narrower=self._narrower_clearances())
        if waypoints is None:
            waypoints = np.stack([position[:n], ctx.goal_w[:n]])
        points = waypoints if n == 3 else np.column_stack([waypoints,
                                                           np.full(len(waypoints), self.altitude)])
        clearance = arena.sdf(points) if arena.obstacles else None
        self.guide = GuideFollower(waypoints, cfg.lookahead_m, clearance,
                                   cfg.guide_preferred_clearance_m,
                                   extend=self.min_speed > 0)  # the fixed-wing flies through

    def _curvature_guide(self, arena: Arena, position: np.ndarray,
                         velocity: np.ndarray) -> np.ndarray | None:
        """The fixed-wing's flyable guide (:func:`curvature_bounded_path`), float[P, 2], or
        None when no search succeeds.

        The search carries the aircraft's L1 flight along the path at ``guide_speed_m_s``
        and asks it to keep ``guide_search_clearance_m`` (d_s + the vehicle radius), then
        0.5 m less each try down to ``guide_clearance_m``; the path itself keeps 1 m less
        (at least ``guide_clearance_m``). The first path found wins; the clearance its
        flight keeps is ``self.guide_flight_clearance`` (None: no path).
        """
        cfg, ctx = self.config, self.context
        cmap = ClearanceMap(arena, self.altitude, 0.5, cfg.bounds_margin_m + cfg.guide_margin_m)
        heading = math.atan2(velocity[1], velocity[0])
        flight = cfg.guide_search_clearance_m
        while True:
            path = curvature_bounded_path(
                cmap, position[:2], heading, ctx.goal_w[:2], turn_radius=cfg.guide_turn_radius_m,
                min_clearance=max(cfg.guide_clearance_m, flight - 1.0),
                preferred=cfg.guide_preferred_clearance_m, pursuit_speed=cfg.guide_speed_m_s,
                flight_clearance=flight, max_lateral_acceleration=ctx.max_acceleration,
                clearance_weight=cfg.guide_clearance_weight, greed=cfg.guide_greed)
            if path is not None or flight <= cfg.guide_clearance_m + 1e-9:
                self.guide_flight_clearance = flight if path is not None else None
                return path
            flight = max(flight - 0.5, cfg.guide_clearance_m)

    def _build_qp(self, slots) -> None:
        """A new QP with ``slots`` obstacle slots per sample (an int, or int[H])."""
        cfg = self.config
        L = cfg.length_scale_m
        self._qp = ExpertQP(
            self.context.basis, self.sample_times, slots,
            weights=(cfg.weight_goal / L**2, cfg.weight_input / L**2,
                     cfg.weight_slack_linear / L, cfg.weight_slack_quadratic / L**2),
            velocity_normals=self.velocity_normals, velocity_bound=self.velocity_bound,
            acceleration_normals=self.acceleration_normals,
            acceleration_bound=self.acceleration_bound, min_speed=self.min_speed,
            max_iter=cfg.iteration_cap(), eps=cfg.eps)
        self._previous = None if self._previous is None else (*self._previous[:2], None)

    # --- the planning step -----------------------------------------------------------
    def plan(self, observation: Observation, privileged: Arena | None = None) -> Plan:
        if privileged is None:
            raise ConfigError("the expert is privileged: it needs the arena")
        n, ctx = self.dim, self.context
        basis = ctx.basis
        p0 = observation.position_w[:n].copy()
        if privileged is not self._arena:
            self._prepare(privileged, observation)
        if isinstance(self.scene, SeenSurface):
            self._see(observation)
        v0, a0, previous = self._initial_state(observation)
        v0 = project_into(v0, self.velocity_normals, self.velocity_bound)
        a0 = project_into(a0, self.acceleration_normals, self.acceleration_bound)
        # v_1 = v0 + a0 T_s/(m−1) is fixed by the initial state too: keep it inside
        a0 = a0 * largest_step(v0, a0 * basis.segment_duration / (basis.degree - 1),
                               self.velocity_normals, self.velocity_bound)
        goal = self.guide.local_goal(p0)
        targets = goal - p0  # J_g's goal, relative to p0: float[n], or float[H, n] ...
        if self.config.guide_speed_m_s is not None:  # ... tracking the guide at that speed
            ahead = self.guide.ahead(self.config.guide_speed_m_s * self.sample_times)
            # inside the position bounds: past the goal the guide runs on toward them
            targets = np.clip(ahead, self.bounds_lo, self.bounds_hi) - p0
            goal = targets[-1] + p0
        p_bar = self._linearisation_points(p0, v0, goal, previous)
        normals, offsets = self._halfspaces(p0, v0, p_bar)
        v1 = v0 + a0 * basis.segment_duration / (basis.degree - 1)
        headings = self._headings(v1) if self.min_speed > 0 else None
        qp = self._qp
        # the QP works relative to p0: n·(p − p_o) ≥ d_s  ⇔  n·(p − p0) ≥ offset − n·p0
        relative = offsets - np.einsum("hkn,n->hk", normals, p0)
        qp.set_problem(targets, np.concatenate([np.zeros(n), v0, a0]), normals, relative,
                       self.bounds_lo - p0, self.bounds_hi - p0, headings)
        x0 = y0 = None
        if previous is not None:
            x0 = np.concatenate([previous.stacked - np.tile(p0, basis.num_points),
                                 np.zeros(qp.ns)])
            y0 = self._shifted_duals()
        points, info, _, y = qp.solve(x0, y0)
        # near a bound and heading out: retry without the position bounds (the fixed-wing,
        # which cannot stop, on any failure: OSQP may only hit its iteration cap there)
        relaxed = points is None and ("infeasible" in str(info.status) or self.min_speed > 0)
        if relaxed:
            qp.relax_bounds()
            points, info, _, y = qp.solve(x0, y0)
        if points is not None and self._checks_clearance():
            points, y, normals, offsets = self._check_clearance(
                points, y, p0, targets, np.concatenate([np.zeros(n), v0, a0]), normals,
                offsets)
        constraints = ExpertConstraints(self.sample_times, normals, offsets,
                                        self.velocity_normals, self.velocity_bound,
                                        self.acceleration_normals, self.acceleration_bound,
                                        self.min_speed, headings)
        plan_info = {"constraints": constraints, "iterations": int(info.iter),
                     "status": str(info.status), "local_goal": goal, "relaxed": relaxed}
        if points is None:
            trajectory = self._fallback(p0, v0)
            plan_info["fallback"] = True
            self._previous = None
        else:
            trajectory = PiecewiseBezier(points + p0, basis.segment_duration)
            self._previous = (trajectory, observation.time_s, y)
        return Plan(trajectory=trajectory, info=plan_info)

    def _checks_clearance(self) -> bool:
        cfg = self.config
        return (cfg.clearance_check_m is not None and self.dim == 3
                and cfg.obstacle_points == "nearest" and self.tree is not None)

    def _check_clearance(self, points: np.ndarray, y: np.ndarray, p0: np.ndarray,
                         targets: np.ndarray, initial: np.ndarray, normals: np.ndarray,
                         offsets: np.ndarray):
        """The final clearance check (``clearance_check_m``): ``points`` (float[M, m+1, 3],
        relative to p0) as solved, or a re-solve with half of each sample's slots linearised
        at the plan's own samples, whichever keeps more clearance; returns (points, duals,
        normals, offsets) of the plan chosen."""
        qp, sampling = self._qp, self._check_sampling
        floor = self.context.vehicle_radius_m + self.config.clearance_check_m
        best = (float(self.scene.sdf(sampling @ points.reshape(-1, 3) + p0).min()),
                points, y, normals, offsets)
        slots = normals.shape[1]
        half = slots // 2
        for _ in range(CHECK_ROUNDS):
            if best[0] >= floor:
                break
            own = self._sample_rows @ best[1].reshape(-1, 3) + p0  # float[H, 3], world
            own_normals, own_offsets = self._halfspaces(p0, initial[3:6], own)
            mixed_normals = np.concatenate([normals[:, :half], own_normals[:, :slots - half]],
                                           axis=1)
            mixed_offsets = np.concatenate([offsets[:, :half], own_offsets[:, :slots - half]],
                                           axis=1)
            relative = mixed_offsets - np.einsum("hkn,n->hk", mixed_normals, p0)
            qp.set_problem(targets, initial, mixed_normals, relative, self.bounds_lo - p0,
                           self.bounds_hi - p0)
            x0 = np.concatenate([best[1].reshape(-1), np.zeros(qp.ns)])
            solved, _, _, y_solved = qp.solve(x0)
            if solved is None:
                break
            clearance = float(self.scene.sdf(sampling @ solved.reshape(-1, 3) + p0).min())
            if clearance <= best[0]:
                break
            best = (clearance, solved, y_solved, mixed_normals, mixed_offsets)
        return best[1:]

    def label(self, observation: Observation, privileged: Arena) -> Plan:
        """The expert's plan from the observed state alone, as DAgger's labeller asks for it
        at a state another planner flew into: the initial velocity and acceleration are the
        observed ones (projected into the bounds), with no warm start, linearisation or
        duals from a plan of its own that was never flown; and when the vehicle is more than
        ``GUIDE_RESEARCH_M`` from the guide, the guide is searched again from here."""
        if privileged is self._arena and self._off_guide(observation.position_w[:self.dim]):
            self._search_guide(self.scene, observation.position_w, observation.velocity_w)
        self._previous = None
        self._from_observation = True
        try:
            return self.plan(observation, privileged)
        finally:
            self._from_observation = False
            self._previous = None

    def _see(self, observation: Observation) -> None:
        """``knowledge="seen"``: add what the newest depth frame shows; where a newly seen
        point blocks the guide, search it again from here."""
        surface = self.scene
        new = surface.update(observation.depth_m[-1], observation.position_w,
                             observation.rotation_wb)
        if not len(new):
            return
        self.cloud = surface.points_w
        self.tree = cKDTree(self.cloud)
        cfg = self.config
        if blocks(new, self.guide.points,
                  cfg.guide_clearance_m + cfg.spacing_m(self.context.platform)):
            self._search_guide(surface, observation.position_w, observation.velocity_w)
        else:  # the guide's clearance, which slows it through narrow passages, is news too
            self.guide.clearance = surface.sdf(self.guide.points)

    def _off_guide(self, p0: np.ndarray) -> bool:
        """Whether ``p0`` lies more than ``GUIDE_RESEARCH_M`` from the guide polyline."""
        a, b = self.guide.points[:-1], self.guide.points[1:]
        if len(a) == 0:
            return True
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", p0 - a, ab) / np.maximum(
            np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
        distance = np.linalg.norm(a + t[:, None] * ab - p0, axis=1).min()
        return bool(distance > GUIDE_RESEARCH_M)

    def _initial_state(self, observation: Observation):
        """(v0, a0, the previous plan shifted to now — or None on the first step)."""
        n = self.dim
        if self._previous is None:
            a0 = (observation.acceleration_w[:n].copy() if self._from_observation
                  else np.zeros(n))
            return observation.velocity_w[:n].copy(), a0, None
        trajectory, made_at, _ = self._previous
        elapsed = observation.time_s - made_at
        shifted_samples = trajectory.position(self._fit_times + elapsed)
        basis = self.context.basis
        shifted = PiecewiseBezier(fit_positions(basis, self._fit_times, shifted_samples),
                                  basis.segment_duration)
        v0 = trajectory.velocity(elapsed)
        a0 = trajectory.acceleration(elapsed)
        return v0, a0, shifted

    def _linearisation_points(self, p0: np.ndarray, v0: np.ndarray, goal: np.ndarray,
                              previous: PiecewiseBezier | None) -> np.ndarray:
        """p̄_i, float[H, n]: where the obstacle constraints are linearised.

        ``linearize="previous"`` (the paper): the previous solution at t_i (on the first step,
        a straight line toward the goal at full speed). ``"guide"``: the guide path at
        ``speed × t_i`` beyond the progress, with speed ≥ half the maximum, so that the
        half-spaces of a gap's edges open along the guide instead of closing it (linearised
        about a plan stopped before a wall, the points of the wall's face forbid crossing
        its plane, opening included).
        """
        ctx = self.context
        if self.config.linearize == "guide":
            speed = max(float(np.linalg.norm(v0)), 0.5 * ctx.max_speed)
            return self.guide.ahead(speed * self.sample_times)
        if previous is not None:
            return previous.position(self.sample_times)
        heading = goal - p0
        length = np.linalg.norm(heading)
        reach = np.minimum(ctx.max_speed * self.sample_times, length)
        return p0 + reach[:, None] * (heading / max(length, 1e-9))

    def _shifted_duals(self) -> np.ndarray | None:
        if self._previous is None or self._previous[2] is None:
            return None
        y = self._previous[2].copy()
        qp = self._qp
        obs = qp.blocks["obs"].start
        duals = y[obs:obs + qp.ns]
        blocks = np.split(duals.copy(), qp.slot_start[1:])
        for i in range(qp.H - 1):  # sample i+1 of the last step is sample i now
            start, size = qp.slot_start[i], qp.capacity[i]
            shifted = blocks[i + 1][:size]
            duals[start:start + size] = np.pad(shifted, (0, size - len(shifted)))
        return y

    def _halfspaces(self, p0: np.ndarray, v0: np.ndarray, p_bar: np.ndarray):
        """Normals float[H, K, n] and offsets float[H, K] of the obstacle half-spaces."""
        cfg, n, H = self.config, self.dim, len(self.sample_times)
        if self.tree is None:
            slots = self._qp.slots if self._qp is not None else 1
            if self._qp is None:
                self._build_qp(slots)
            return np.zeros((H, slots, n)), np.full((H, slots), -np.inf)
        if cfg.obstacle_points == "nearest":
            k = min(cfg.nearest_k, len(self.cloud))
            _, index = self.tree.query(p_bar, k=k)
            index = index.reshape(H, k)
            points = self.cloud[index]  # [H, k, n]
            used = np.linalg.norm(points - p0, axis=-1) <= cfg.perception_range_m
            slots = cfg.nearest_k
        else:
            in_range = self.cloud[np.array(
                self.tree.query_ball_point(p0, cfg.perception_range_m), dtype=np.int64)]
            used = self._can_bind(p0, v0, p_bar, in_range)  # [H, k]
            counts = used.sum(axis=1)
            k = int(counts.max(initial=0))
            if self._qp is None or np.any(counts > self._qp.capacity):
                self._build_qp(slot_capacity(counts))  # a new OSQP setup
            slots = self._qp.slots
            # per sample, the points whose half-space can bind, in cloud order, first
            order = np.argsort(~used, axis=1, kind="stable")[:, :k]
            points = in_range[order]  # [H, k, n]
            used = np.take_along_axis(used, order, axis=1)
        delta = p_bar[:, None, :] - points
        distance = np.linalg.norm(delta, axis=-1, keepdims=True)
        unit = np.where(distance > 1e-9, delta / np.maximum(distance, 1e-9), 0.0)
        unit[~used] = 0.0
        normals = np.zeros((H, slots, n))
        offsets = np.full((H, slots), -np.inf)
        normals[:, :k] = unit
        rhs = cfg.safety_distance_m + np.einsum("hkn,hkn->hk", unit, points)
        offsets[:, :k] = np.where(used & (distance[..., 0] > 1e-9), rhs, -np.inf)
        return normals, offsets

    def _can_bind(self, p0: np.ndarray, v0: np.ndarray, p_bar: np.ndarray,
                  points: np.ndarray) -> np.ndarray:
        """bool[H, k]: which points' half-spaces (eq. 17 about p̄_i) some reachable sample
        position could violate. Every velocity control point lies in the velocity polytope,
        inside ‖v‖ ≤ v_max (v0 and v1 are projected into it), so sample i stays within
        v_max·t_i of p0; every acceleration control point lies inside ‖a‖ ≤ a_max (a0 is
        projected too), so it also stays within a_max·t_i²/2 of p0 + v0·t_i. A half-space
        that either ball satisfies with clearance d_s never binds, its slack is 0 at the
        optimum, and dropping it leaves the QP's solution unchanged (2 % + 5 cm of margin for
        OSQP's tolerance). The ``all`` mode keeps the rest — every point in range that can
        matter."""
        ctx, t = self.context, self.sample_times
        delta = p_bar[:, None, :] - points  # [H, k, n]
        unit = delta / np.maximum(np.linalg.norm(delta, axis=-1, keepdims=True), 1e-9)
        margin = self.config.safety_distance_m + 0.05
        by_speed = np.einsum("hkn,kn->hk", unit, p0 - points) < (
            margin + 1.02 * ctx.max_speed * t)[:, None]
        coasting = p0 + t[:, None] * v0  # [H, n]
        by_acceleration = np.einsum("hkn,hkn->hk", unit, coasting[:, None, :] - points) < (
            margin + 1.02 * 0.5 * ctx.max_acceleration * t**2)[:, None]
        return by_speed & by_acceleration

    def _headings(self, v1: np.ndarray) -> np.ndarray:
        """The heading along which ‖v‖ ≥ v_min is linearised, for each free velocity point:
        the direction of v_1, the last velocity point the initial state fixes. (Headings
        taken from the previous plan's points made the QP infeasible in sharp turns; from
        v_1 every free point can reach the bound, and re-planning at 10 Hz lets the heading
        turn.)"""
        basis = self.context.basis
        count = basis.num_segments * basis.degree - 2
        return np.tile(v1 / max(np.linalg.norm(v1), 1e-9), (count, 1))

    def _fallback(self, p0: np.ndarray, v0: np.ndarray) -> PiecewiseBezier:
        basis, t = self.context.basis, self._fit_times
        if self.min_speed > 0:  # cannot stop: hold the heading at (at least) the minimum
            speed = max(np.linalg.norm(v0), self.min_speed)
            velocity = v0 / max(np.linalg.norm(v0), 1e-9) * speed
            samples = p0 + t[:, None] * velocity
        else:  # brake to rest at the horizon: a = −v0 / T_h, inside the bounds
            samples = p0 + t[:, None] * v0 - 0.5 * (t**2)[:, None] * v0 / basis.horizon
        return PiecewiseBezier(fit_positions(basis, t, samples, p0), basis.segment_duration)
