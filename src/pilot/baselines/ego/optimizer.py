"""EGO-Planner's rebound optimisation (``bspline_optimizer.cpp``), term for term.

Control points ``Q`` float[N, 3] (m, world) of a uniform cubic B-spline with interval
``dt``; the first and last 3 are fixed, ``Q[3:N-3]`` are the variables. Each control point
carries a list of {p, v} pairs (a point on an obstacle's free side and the direction out
of it) found by A* around the obstacles that the spline crosses (``init_control_points``,
and again mid-optimisation when a control point enters a new obstacle: the *rebound*).

Costs (docs/baselines.md; no Δt scaling of smoothness, per-axis feasibility):

- smoothness ``J_s = Σ ‖Q_{i+3} − 3Q_{i+2} + 3Q_{i+1} − Q_i‖²``;
- collision: for each pair of Q_i (3 ≤ i ≤ N−4), ``c = s_f − (Q_i − p)·v`` costs ``c³``
  for 0 < c < s_f and ``3s_f c² − 3s_f² c + s_f³`` beyond (C² at c = s_f);
- feasibility: per axis, ``(v_r − v_max)² / dt²`` above the velocity limit and
  ``(a_r − a_max)²`` above the acceleration limit;
- fitness (refinement): the distance of each knot point to the time-stretched reference in
  an ellipsoid metric (axial semi-axis 5, radial 1).

L-BFGS is scipy's (L-BFGS-B without bounds, memory 16, 200 iterations) with EGO's own
stopping rule ``‖g‖₂ ≤ g_eps · max(1, ‖x‖₂)`` and its early exit on a rebound, both in the
iteration callback. Line searches differ (scipy's ``dcsrch`` vs EGO's Moré–Thuente); an
L-BFGS-B line-search stop counts as converged, as EGO's ``LBFGS_STOP`` does. scipy's
L-BFGS-B calls BLAS, whose results depend on its thread count in the last bits, which the
rebound loop amplifies: :func:`one_blas_thread` pins BLAS to one thread while the planner
works, so a seed replays the same in any process (a trial worker already runs one).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize
from threadpoolctl import ThreadpoolController

from pilot.baselines.ego import bspline
from pilot.baselines.ego.astar import AStar
from pilot.baselines.ego.costs import (
    ORDER,
    collision_cost,
    feasibility_cost,
    fitness_cost,
    smoothness_cost,
)
from pilot.domain import bounded, check_domains
from pilot.mapping.voxel import VoxelMap

ENOUGH_INTERVAL = 2
MAX_REBOUNDS = 20
MAX_RESTARTS = 3
#: why a cost weight and the clearance (here and in :class:`~pilot.baselines.ego.planner.EgoConfig`)
WEIGHT_NOTE = ("a cost weight, not a sign flip; EGO's gradient stop is absolute, so beyond 10³ "
               "solves run to their iteration cap")
CLEARANCE_NOTE = ("wider than the arenas' 1.3 m openings: beyond 2 m every path through them "
                  "costs")
_BLAS: ThreadpoolController | None = None


def one_blas_thread():
    """A context in which numpy's and scipy's BLAS run on one thread (see the module doc)."""
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


@dataclass(frozen=True)
class Weights:
    """λ_s, λ_c, λ_d, λ_f and the clearance ``dist0`` (m) of ``advanced_param.xml``."""

    smooth: float = bounded(1.0, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    collision: float = bounded(0.5, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    feasibility: float = bounded(0.1, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    fitness: float = bounded(1.0, ge=0, le=1e3, kind="computational", note=WEIGHT_NOTE)
    clearance_m: float = bounded(0.5, gt=0, le=2, unit="m", note=CLEARANCE_NOTE)

    def __post_init__(self) -> None:
        check_domains(self)


@dataclass
class ControlPoints:
    """The spline being optimised and the {p, v} pairs of each control point."""

    points: np.ndarray
    base: list[list[np.ndarray]] = field(default_factory=list)
    direction: list[list[np.ndarray]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.base:
            self.base = [[] for _ in range(len(self.points))]
            self.direction = [[] for _ in range(len(self.points))]

    def add(self, j: int, p: np.ndarray, v: np.ndarray) -> None:
        self.base[j].append(np.asarray(p, float))
        self.direction[j].append(np.asarray(v, float))

    def packed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(owner int64[K], base float[K, 3], direction float[K, 3])."""
        owner = [j for j, pairs in enumerate(self.base) for _ in pairs]
        if not owner:
            return np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3))
        return (np.array(owner, np.int64), np.array([p for ps in self.base for p in ps]),
                np.array([v for vs in self.direction for v in vs]))

    @property
    def pairs(self) -> int:
        return sum(len(b) for b in self.base)


class ReboundOptimizer:
    """EGO's ``BsplineOptimizer`` over a :class:`VoxelMap` (its inflated grid).

    Args:
        grid: the map (read at each call: the planner keeps integrating it).
        max_vel, max_acc: per-axis limits (m/s, m/s²).
        weights: the cost weights and clearance.
        astar: the A* workspace.
    """

    def __init__(self, grid: VoxelMap, max_vel: float, max_acc: float,
                 weights: Weights | None = None, astar: AStar | None = None) -> None:
        self.grid, self.max_vel, self.max_acc = grid, max_vel, max_acc
        self.weights = weights or Weights()
        self.astar = astar or AStar()
        #: cumulative counts; ``search_s``: wall time in A* (s) since the caller zeroed it
        self.stats = {"evaluations": 0, "rebounds": 0, "restarts": 0, "astar_failures": 0}
        self.search_s = 0.0

    # -- map queries ---------------------------------------------------------------------
    def occupied(self, points: np.ndarray) -> np.ndarray:
        return self.grid.is_inflated(points)

    def _search(self, start: np.ndarray, end: np.ndarray) -> np.ndarray | None:
        started = time.perf_counter()
        path = self.astar.search(self.grid.inflated, self.grid.lo, self.grid.resolution,
                                 start, end, self.grid.resolution)
        self.search_s += time.perf_counter() - started
        if path is None:
            self.stats["astar_failures"] += 1
        return path

    # -- {p, v} pairs --------------------------------------------------------------------
    def init_control_points(self, cps: ControlPoints) -> list[np.ndarray]:
        """``initControlPoints``: segment the spline by the obstacles its control polygon
        crosses (the nearest 2/3), A* around each, and append the pairs. Returns the A*
        paths (as upstream, none are assigned when one search fails)."""
        q = cps.points
        n = len(q)
        res = self.grid.resolution
        spacing = np.linalg.norm(q[0] - q[-1]) / (n - 1)
        step = res / spacing / 2 if spacing > 0 else 1.0
        i_end = n - ORDER - (n - 2 * ORDER) // 3
        alphas, a = [], 1.0
        while a >= 0.0:
            alphas.append(a)
            a -= step
        alphas = np.array(alphas)
        rows = list(range(ORDER, i_end + 1))
        if not rows:
            return []
        samples = np.concatenate([alphas[:, None] * q[i - 1] + (1 - alphas[:, None]) * q[i]
                                  for i in rows])
        occupancy = self.occupied(samples).reshape(len(rows), len(alphas))
        segments = []
        same, last = ENOUGH_INTERVAL + 1, False
        got_start = got_end = maybe_end = False
        in_id = out_id = 0
        for r, i in enumerate(rows):
            for occ in occupancy[r]:
                if occ and not last:
                    if same > ENOUGH_INTERVAL or i == ORDER:
                        in_id, got_start = i - 1, True
                    same, maybe_end = 0, False
                elif not occ and last:
                    out_id, maybe_end, same = i, True, 0
                else:
                    same += 1
                if maybe_end and (same > ENOUGH_INTERVAL or i == n - ORDER):
                    maybe_end, got_end = False, True
                last = occ
                if got_start and got_end:
                    got_start = got_end = False
                    segments.append((in_id, out_id))
        paths = []
        for first, second in segments:
            path = self._search(q[first], q[second])
            if path is None:
                return paths  # "a star error, force return"
            paths.append(path)
        for (first, second), path in zip(segments, paths, strict=True):
            self._assign(cps, path, first, second, corner_case=True)
        return paths

    def _assign(self, cps: ControlPoints, path: np.ndarray, first: int, second: int,
                corner_case: bool) -> None:
        """Steps 2–3 of ``initControlPoints`` (and of the rebound check) for one segment."""
        q, res = cps.points, self.grid.resolution
        flagged = np.zeros(len(q), dtype=bool)
        got = -1
        for j in range(first + 1, second):
            law = q[j + 1] - q[j - 1]
            s = _intersection(path, q[j], law)
            if s is None:
                continue
            got = j
            flagged[j] = True
            length = float(np.linalg.norm(s - q[j]))
            if length <= 1e-5:
                if not corner_case:  # the rebound version's guard
                    got = -1
                continue
            a = length
            while a >= 0.0:
                point = (a / length) * s + (1 - a / length) * q[j]
                occ = bool(self.occupied(point[None])[0])
                if occ or a < res:
                    if occ:
                        a += res
                    cps.add(j, (a / length) * s + (1 - a / length) * q[j],
                            (s - q[j]) / length)
                    break
                a -= res
        if corner_case and second - first == 1:
            law = q[second] - q[first]
            middle = (q[second] + q[first]) / 2
            s = _intersection(path, middle, law)
            if s is not None and np.linalg.norm(s - middle) > 0.01:
                flagged[first] = True
                cps.add(first, q[first], (s - middle) / np.linalg.norm(s - middle))
                got = first
        if got < 0:
            return
        for j in range(got + 1, second + 1):
            if not flagged[j] and cps.base[j - 1]:
                cps.add(j, cps.base[j - 1][-1], cps.direction[j - 1][-1])
        for j in range(got - 1, first - 1, -1):
            if not flagged[j] and cps.base[j + 1]:
                cps.add(j, cps.base[j + 1][-1], cps.direction[j + 1][-1])

    def check_collision_and_rebound(self, cps: ControlPoints) -> str | None:
        """``check_collision_and_rebound``: ``"rebound"`` when a control point entered an
        obstacle that none of its pairs knows (new pairs appended), ``"error"`` when no
        free control point follows it, None otherwise."""
        q, res = cps.points, self.grid.resolution
        n = len(q)
        end_idx = n - ORDER
        i_end = end_idx - (end_idx - ORDER) // 3
        occupied = self.occupied(q)
        segments = []
        i = ORDER - 1
        while i <= i_end:
            occ = bool(occupied[i])
            if occ and any((q[i] - p) @ v < res for p, v in zip(cps.base[i], cps.direction[i],
                                                                strict=True)):
                occ = False
            if occ:
                before = [j for j in range(i - 1, -1, -1) if not occupied[j]]
                after = [j for j in range(i + 1, n) if not occupied[j]]
                if not after:
                    return "error"  # the terminal point is in an obstacle
                segments.append((before[0] if before else 0, after[0]))
                i = after[0] + 1
            i += 1
        if not segments:
            return None
        for first, second in segments:
            path = self._search(q[first], q[second])
            if path is not None:
                self._assign(cps, path, first, second, corner_case=False)
        return "rebound"

    # -- optimisation --------------------------------------------------------------------
    def _lbfgs(self, fun, x0: np.ndarray, g_eps: float, state: dict) -> np.ndarray:
        def callback(intermediate_result):
            if state["stop"] is not None:
                raise StopIteration  # EGO's earlyExit
            x = intermediate_result.x
            if np.linalg.norm(state["grad"]) <= g_eps * max(1.0, float(np.linalg.norm(x))):
                raise StopIteration  # EGO's convergence test

        result = minimize(fun, x0, jac=True, method="L-BFGS-B", callback=callback,
                          options={"maxcor": 16, "maxiter": 200, "gtol": 0.0, "ftol": 0.0,
                                   "maxls": 40})
        return result.x

    def first_hit(self, points: np.ndarray, dt: float) -> float | None:
        """The first time (s) in the first 2/3 of the spline at which it is inflated-occupied,
        sampled as upstream (one sample per voxel of its end-to-end distance); None: free."""
        total = bspline.duration(points, dt)
        ends = bspline.evaluate(points, dt, np.array([0.0, total]))
        span = float(np.linalg.norm(ends[1] - ends[0])) / self.grid.resolution
        step = total / span if span > 0 else total
        times = np.arange(0.0, total * 2 / 3, step) if step > 0 else np.zeros(1)
        if not len(times):
            return None
        hit = self.occupied(bspline.evaluate(points, dt, times))
        return float(times[np.argmax(hit)]) if hit.any() else None

    def rebound_optimize(self, cps: ControlPoints, dt: float) -> bool:
        """``rebound_optimize``: optimise ``cps.points`` in place; True when the result is
        collision-free over its first 2/3."""
        w = self.weights
        n = len(cps.points)
        lam_c = w.collision
        restarts = rebounds = 0
        while True:
            state = {"stop": None, "grad": None, "evals": 0}
            packed = [cps.packed(), cps.pairs]

            def fun(x, state=state, packed=packed, lam_c=lam_c):
                cps.points[ORDER:n - ORDER] = x.reshape(-1, 3)
                fs, gs = smoothness_cost(cps.points)
                state["stop"] = None
                if state["evals"] > 3 and fs / (n - 2 * ORDER) < 0.1:
                    state["stop"] = self.check_collision_and_rebound(cps)
                    if cps.pairs != packed[1]:
                        packed[:] = [cps.packed(), cps.pairs]
                fc, gc = collision_cost(cps.points, *packed[0], w.clearance_m)
                fd, gd = feasibility_cost(cps.points, dt, self.max_vel, self.max_acc)
                state["evals"] += 1
                grad = (w.smooth * gs + lam_c * gc + w.feasibility * gd)[ORDER:n - ORDER]
                state["grad"] = grad.ravel()
                return w.smooth * fs + lam_c * fc + w.feasibility * fd, state["grad"].copy()

            x = self._lbfgs(fun, cps.points[ORDER:n - ORDER].ravel().copy(), 0.01, state)
            cps.points[ORDER:n - ORDER] = x.reshape(-1, 3)
            self.stats["evaluations"] += state["evals"]
            if state["stop"] == "error":
                return False
            if state["stop"] == "rebound":
                rebounds += 1
                self.stats["rebounds"] += 1
                if rebounds > MAX_REBOUNDS:
                    return False
                continue
            hit = self.first_hit(cps.points, dt)
            if hit is None:
                return True
            if hit <= dt:
                return False  # "first 3 control points in obstacles"
            restarts += 1
            self.stats["restarts"] += 1
            if restarts >= MAX_RESTARTS:
                return False
            self.init_control_points(cps)
            lam_c *= 2

    def refine_optimize(self, points: np.ndarray, dt: float,
                        reference: np.ndarray) -> tuple[np.ndarray, bool]:
        """``refine_optimize``: smoothness + fitness to the time-stretched ``reference`` +
        feasibility (g_eps 0.001, no rebound). Returns (points, collision-free)."""
        w = self.weights
        q = points.copy()
        n = len(q)
        state = {"stop": None, "grad": None, "evals": 0}

        def fun(x):
            q[ORDER:n - ORDER] = x.reshape(-1, 3)
            fs, gs = smoothness_cost(q)
            ff, gf = fitness_cost(q, reference)
            fd, gd = feasibility_cost(q, dt, self.max_vel, self.max_acc)
            state["evals"] += 1
            grad = (w.smooth * gs + w.fitness * gf + w.feasibility * gd)[ORDER:n - ORDER]
            state["grad"] = grad.ravel()
            return w.smooth * fs + w.fitness * ff + w.feasibility * fd, state["grad"].copy()

        x = self._lbfgs(fun, q[ORDER:n - ORDER].ravel().copy(), 0.001, state)
        self.stats["evaluations"] += state["evals"]
        q[ORDER:n - ORDER] = x.reshape(-1, 3)
        return q, self.first_hit(q, dt) is None


def _intersection(path: np.ndarray, point: np.ndarray, law: np.ndarray) -> np.ndarray | None:
    """Where the A* path crosses the plane through ``point`` with normal ``law``, marching
    from the path's middle (upstream's loop, stopped at the path's ends)."""
    idx = len(path) // 2
    val = float((path[idx] - point) @ law)
    first = val
    while True:
        last = idx
        idx = idx - 1 if val >= 0 else idx + 1
        if idx < 0 or idx >= len(path):
            return None
        val = float((path[idx] - point) @ law)
        if val * first <= 0 and (abs(val) > 0 or abs(first) > 0):
            denom = float(law @ (path[idx] - path[last]))
            if denom == 0:
                return None
            return path[idx] + (path[idx] - path[last]) * (float(law @ (point - path[idx]))
                                                           / denom)
