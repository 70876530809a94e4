"""The student's plan projected into the vehicle's dynamic limits, at inference time.

The network's control points P_s (float[M, m+1, n], world frame) promise nothing about the
speed and acceleration they imply, nor that consecutive plans join: the tracking controller
turns a jump between the plan it was flying and the next one into a feedback acceleration,
which is how the paper-protocol student's flown acceleration exceeded the 4 m/s² limit for
5.5 % of its Dense flight time while its commands stayed almost within it.
:class:`DynamicProjection` solves

    min ‖U − U_s‖²  s.t.  A_c U = c(0, v0, a0)      (the start state, C² joints)
                          D_1 U ∈ velocity polytope, D_2 U ∈ acceleration polytope

over the stacked control points U relative to the vehicle's position, with the expert's
inner polytopes (:func:`pilot.geometry.polytope.inner_polytope`, N = 8, ζ = 0.35) and the
expert's start state: v0 and a0 are those of the previous projected plan at the time
elapsed since it was made (on the first step, or after a step that kept the network's own
plan, the observed velocity and zero acceleration), projected into their polytopes, a0
shortened so that the second velocity control point stays inside; the control points the
start state fixes are not constrained again. By the convex-hull property the projected
plan's velocity and acceleration stay inside the polytopes over the whole horizon.

With ``box`` (the ``geofence`` option of the student planners) the QP also keeps every
position control point the start state leaves free inside a world box — the episode's
region less the vehicle radius — so the whole plan stays in it (the convex hull again).
The box is soft: each coordinate may leave it by a slack σ ≥ 0 that costs
``BOX_PENALTY`` σ (an exact penalty: where the box can be kept, it is), so the QP stays
feasible where no plan within the limits can keep the box (the vehicle already too fast
toward a face), and then brakes as hard as the limits allow. A step whose solution leaves
the box by more than ``OUTSIDE_M`` is counted (:attr:`outside`; the planner's event
``geofence_outside``).

With ``guard_times`` (the student's depth guard, :mod:`pilot.planners.guard`) the QP also
holds one half-space row per guard sample time t_j, inactive until :meth:`repair` loads it:
n_jᵀ p(t_j) + σ_j ≥ b_j with a slack σ_j ≥ 0 costing ``HALFSPACE_PENALTY`` σ_j (exact again:
where the half-spaces can be kept within the limits, they are).

The equality-constrained least-squares solution is exact and closed-form (one matrix
product); when it already meets the polytopes it is the projection. Otherwise OSQP solves
the QP (its pattern set up once per episode, warm-started from that solution). A step OSQP
does not solve keeps the network's plan and is flagged (``info["fallback"]``), so the episode
log counts it. docs/results.md (the shipped runs) and lab/limits-projection/ (the experiment
that made it the default) give what it costs and buys (SR, CT, the share of
flight time above the limits).
"""

from __future__ import annotations

import numpy as np
import osqp
from scipy import sparse

from pilot.geometry.bezier import BezierBasis
from pilot.geometry.polytope import inner_polytope, largest_step, project_into
from pilot.planners.base import EpisodeContext

ACCEPTED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
POLYTOPE_DIRECTIONS = 8  # as the expert's (MPCExpertConfig)
VERTICAL_FRACTION = 0.35
EPS = 1e-3  # OSQP's tolerances (m, m/s, m/s² scale)
SLACK = 1e-9  # a closed-form solution this far outside a facet counts as inside
BOX_PENALTY = 10.0  # the cost of the box's slack, × σ (an exact penalty: the control points'
# cost ‖U − U_s‖² / 2 pulls with ‖U − U_s‖, a few metres at most; a quadratic penalty made
# OSQP stall where the box and the limits conflict)
OUTSIDE_M = 0.01  # a slack above this counts as leaving the box (below: the soft box's give)
HALFSPACE_PENALTY = 100.0  # the cost of a guard half-space's slack, × σ (exact, as the box's;
# larger than the box's: a few centimetres into an observed obstacle cost more than ‖U − U_s‖)


def region_box(context: EpisodeContext) -> tuple[np.ndarray, np.ndarray]:
    """The geofence's box: the episode's region less the vehicle radius, (lo, hi) float[n]
    each (m, world; n = the plan's dimension)."""
    n, margin = context.basis.dim, context.vehicle_radius_m
    return context.bounds.lo[:n] + margin, context.bounds.hi[:n] - margin


class DynamicProjection:
    """The projection QP of one plan shape and one vehicle's limits."""

    def __init__(self, basis: BezierBasis, max_speed: float, max_acceleration: float,
                 box: tuple[np.ndarray, np.ndarray] | None = None,
                 guard_times: np.ndarray | None = None) -> None:
        """``box``: (lo, hi), float[n] each (m, world), the box the plan's free position
        control points must stay in; None: no position rows. ``guard_times``: float[J] the
        times (s, in the horizon) of the half-space rows :meth:`repair` uses; None: none."""
        n, nu = basis.dim, basis.num_variables
        self.basis = basis
        self.normals, bounds = inner_polytope(n, POLYTOPE_DIRECTIONS, VERTICAL_FRACTION)
        self.velocity_bound = max_speed * bounds
        self.acceleration_bound = max_acceleration * bounds
        a_c, _ = basis.continuity_map(np.zeros(n), np.zeros(n), np.zeros(n))
        # the control points the start state fixes (v_0, v_1, a_0) are left out
        vel = basis.derivative_map(1)[2 * n:].reshape(-1, n, nu)
        acc = basis.derivative_map(2)[n:].reshape(-1, n, nu)
        self.G = np.vstack([np.einsum("fn,gnu->gfu", self.normals, vel).reshape(-1, nu),
                            np.einsum("fn,gnu->gfu", self.normals, acc).reshape(-1, nu)])
        self.h = np.concatenate([np.tile(self.velocity_bound, len(vel)),
                                 np.tile(self.acceleration_bound, len(acc))])
        self.A = a_c
        # U = t − K (A t − c): the closest point to t on {A U = c}
        self.K = a_c.T @ np.linalg.inv(a_c @ a_c.T)
        self._eq = len(a_c)
        # the box rows (with ``box``): every coordinate of the control points after the 3 the
        # start state fixes, relative to the vehicle (so their bounds move with it), each with
        # a slack σ ≥ 0 costing BOX_PENALTY · σ
        self.box = None if box is None else tuple(np.asarray(b, float) for b in box)
        self._free = nu - 3 * n if box is not None else 0
        f = self._free
        # bounds by row: A_c U = c; G U ≤ h; U + σ ≥ lo; U − σ ≤ hi; σ ≥ 0 (lo, hi per step)
        self.l = np.concatenate([np.zeros(self._eq), np.full(len(self.h), -np.inf),
                                 np.zeros(f), np.full(f, -np.inf), np.zeros(f)])
        self.u = np.concatenate([np.zeros(self._eq), self.h, np.full(3 * f, np.inf)])
        P = sparse.identity(nu, format="csc")
        A = sparse.csc_matrix(np.vstack([a_c, self.G]))
        if f:
            pick, eye = sparse.identity(nu, format="csr")[3 * n:], sparse.identity(f)
            P = sparse.block_diag([P, sparse.csc_matrix((f, f))], format="csc")
            A = sparse.bmat([[A, None], [pick, eye], [pick, -eye], [None, eye]], format="csc")
        self._guard = 0
        if guard_times is not None:
            P, A = self._add_halfspace_rows(P, A, np.asarray(guard_times, float))
        self.solver = osqp.OSQP()
        self.solver.setup(P, np.zeros(nu + f + self._guard), A, self.l, self.u,
                          eps_abs=EPS, eps_rel=EPS, max_iter=4000, polishing=False,
                          verbose=False, warm_starting=True)
        #: steps solved in closed form / by OSQP / of those, leaving the box (OUTSIDE_M)
        self.closed_form = self.solved = self.outside = 0
        self._rows: dict[float, np.ndarray] = {}

    def _add_halfspace_rows(self, P, A, times: np.ndarray):
        """P and A with the guard's J half-space rows (S_j U ⊗ n_j + σ_j ≥ b_j) and their
        slacks σ ≥ 0 appended, inactive (l = −∞); the rows' CSC entries remembered for
        :meth:`repair` to overwrite."""
        n, J = self.basis.dim, len(times)
        self.guard_sampling = self.basis.scalar_sampling_matrix(times, 0)  # [J, M(m+1)]
        # a placeholder normal of nonzero components: the pattern keeps every (point, axis)
        # of each sample's support, whatever normal a repair loads
        rows = sparse.csr_matrix(np.kron(self.guard_sampling, np.full(n, 1.0 / np.sqrt(n))))
        eye, zero = sparse.identity(J), sparse.csr_matrix((J, J))
        width = A.shape[1] - self.basis.num_variables  # the box's slacks
        block = rows if not width else sparse.hstack([rows, sparse.csr_matrix((J, width))])
        A = sparse.bmat([[A, None], [block, eye], [None, eye]], format="csc")
        A.sort_indices()
        P = sparse.block_diag([P, zero], format="csc")
        self._guard, self._guard_row = J, A.shape[0] - 2 * J
        self.l = np.concatenate([self.l, np.full(J, -np.inf), np.zeros(J)])
        self.u = np.concatenate([self.u, np.full(2 * J, np.inf)])
        # the CSC entries of the rows' control-point columns: their sample j, point, axis
        columns = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
        entry = np.flatnonzero((A.indices >= self._guard_row)
                               & (A.indices < self._guard_row + J)
                               & (columns < self.basis.num_variables))
        self._guard_entry = entry
        self._guard_index = (A.indices[entry] - self._guard_row, columns[entry] // n,
                             columns[entry] % n)
        self._Ax = A.data.copy()
        return P, A

    def state_at(self, points: np.ndarray, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Velocity and acceleration (float[n], world) of the plan ``points`` at ``time_s``
        after its start (the sampling rows cached: in flight it is always one period)."""
        key = round(float(time_s), 9)
        if key not in self._rows:
            t = np.array([time_s])
            self._rows = {key: np.vstack([self.basis.scalar_sampling_matrix(t, 1),
                                          self.basis.scalar_sampling_matrix(t, 2)])}
        flat = points.reshape(-1, self.basis.dim)  # [M (m+1), n]
        v, a = self._rows[key] @ flat
        return v, a

    def start_state(self, velocity: np.ndarray, acceleration: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """(v0, a0) inside the polytopes, a0 shortened so v_1 stays inside (the expert's
        rule)."""
        v0 = project_into(velocity, self.normals, self.velocity_bound)
        a0 = project_into(acceleration, self.normals, self.acceleration_bound)
        b = self.basis
        a0 = a0 * largest_step(v0, a0 * b.segment_duration / (b.degree - 1), self.normals,
                               self.velocity_bound)
        return v0, a0

    def _start(self, points: np.ndarray, position: np.ndarray, velocity: np.ndarray,
               acceleration: np.ndarray):
        """(target, c, box, x): the stacked relative target, the start-state values, the
        box relative to ``position`` (or None) and the closed-form solution."""
        v0, a0 = self.start_state(velocity, acceleration)
        n = self.basis.dim
        c = np.zeros(self._eq)
        c[n:2 * n], c[2 * n:3 * n] = v0, a0
        target = (points - position).reshape(-1)
        box = None
        if self.box is not None:
            count = self._free // n
            box = (np.tile(self.box[0] - position, count), np.tile(self.box[1] - position, count))
        return target, c, box, target - self.K @ (self.A @ target - c)

    def project(self, points: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                acceleration: np.ndarray) -> np.ndarray | None:
        """The projection of ``points`` (float[M, m+1, n], world) for a plan that starts at
        ``position`` with ``velocity`` and ``acceleration`` (float[n], world; the latter two
        are projected first, :meth:`start_state`); None when OSQP does not solve it."""
        n = self.basis.dim
        target, c, box, x = self._start(points, position, velocity, acceleration)
        if np.all(self.G @ x <= self.h + SLACK) and (
                box is None or np.all((x[3 * n:] >= box[0] - SLACK)
                                      & (x[3 * n:] <= box[1] + SLACK))):
            self.closed_form += 1
            return x.reshape(points.shape) + position
        solved = self.solve_qp(target, c, x, box)
        if solved is None:
            return None
        self.solved += 1
        if box is not None:
            nu = self.basis.num_variables
            self.outside += bool(np.any(solved[nu:nu + self._free] > OUTSIDE_M))
        return solved[:self.basis.num_variables].reshape(points.shape) + position

    def repair(self, points: np.ndarray, position: np.ndarray, velocity: np.ndarray,
               acceleration: np.ndarray, normals: np.ndarray, offsets: np.ndarray
               ) -> np.ndarray | None:
        """As :meth:`project`, with the guard's half-spaces n_jᵀ p(t_j) ≥ b_j loaded (needs
        ``guard_times``): ``normals`` float[J, n] (unit; a zero row leaves its sample free),
        ``offsets`` float[J] (m, world). Always solved by OSQP (the closed form knows no
        half-spaces); None when it does not solve. The rows are inactive again afterwards."""
        J = self._guard
        target, c, box, x = self._start(points, position, velocity, acceleration)
        j, point, axis = self._guard_index
        self._Ax[self._guard_entry] = self.guard_sampling[j, point] * normals[j, axis]
        rows = slice(self._guard_row, self._guard_row + J)
        used = np.any(normals != 0.0, axis=1)
        # relative to the vehicle: nᵀ (p − position) ≥ b − nᵀ position
        self.l[rows] = np.where(used, offsets - normals @ position, -np.inf)
        self.solver.update(Ax=self._Ax)
        try:
            solved = self.solve_qp(target, c, x, box)
        finally:  # inactive again, and no dual of theirs left to warm-start the next solve
            self.l[rows] = -np.inf
            self.solver.warm_start(y=np.zeros(len(self.l)))
        if solved is None:
            return None
        return solved[:self.basis.num_variables].reshape(points.shape) + position

    def solve_qp(self, target: np.ndarray, c: np.ndarray, x0: np.ndarray | None = None,
                 box: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray | None:
        """OSQP's solution (stacked, relative; with a box, the slacks after the control
        points) for ``target`` and start-state values ``c``, the free control points inside
        ``box`` (lo, hi; relative; needed when the projection has one); None when it does
        not solve."""
        self.l[:self._eq] = self.u[:self._eq] = c
        f, J = self._free, self._guard
        q = -target
        if f:
            rows = self._eq + len(self.h)
            self.l[rows:rows + f], self.u[rows + f:rows + 2 * f] = box
            q = np.concatenate([q, np.full(f, BOX_PENALTY)])
            if x0 is not None:
                x0 = np.concatenate([x0, np.zeros(f)])
        if J:
            q = np.concatenate([q, np.full(J, HALFSPACE_PENALTY)])
            if x0 is not None:
                x0 = np.concatenate([x0, np.zeros(J)])
        self.solver.update(q=q, l=self.l, u=self.u)
        if x0 is not None:
            self.solver.warm_start(x=x0)
        result = self.solver.solve(raise_error=False)
        if result.info.status_val == osqp.SolverStatus.OSQP_SIGINT:
            raise KeyboardInterrupt("OSQP solve interrupted")  # the run's, not the solver's
        if result.info.status_val not in ACCEPTED or result.x is None \
                or not np.all(np.isfinite(result.x)):
            return None
        return result.x
