"""The expert's QP (paper eq. 10) with a fixed sparsity pattern, solved by OSQP.

Decision vector ``x = [U; σ]``: the stacked control points U (world frame, m) and one slack
per (sample time, obstacle-point slot): K_i slots at sample i (one K for all, or one per
sample: the ``all`` mode needs few at the first samples and hundreds at the last). Minimise

    J_g + J_u + J_s = Σ_i λ_g ‖S_i U − g‖² + Σ_i λ_u ‖A_i U‖² + Σ λ_s1 σ + λ_s2 σ²

with S_i, A_i the position and acceleration sampling rows at t_i = i·T_h/H, i = 1..H, and

- ``A_c U = c``: the initial position, velocity and acceleration, and C² junctions;
- d_kᵀ v_j ≤ c_v,k and d_kᵀ a_j ≤ c_a,k for every velocity / acceleration control point
  that the initial state does not fix (inner polytopes of the norm balls), and, with a minimum
  speed (fixed-wing), h_jᵀ v_j ≥ v_min along the previous heading h_j;
- the free position control points inside the bounds (less a margin);
- n_ikᵀ S_i U + σ_ik ≥ d_s + n_ikᵀ p_ik for each slot (eq. 16–17 linearised); an unused
  slot has n = 0 and no lower bound;
- σ ≥ 0.

P never changes; each step updates q, l, u and the values of A (the obstacle rows and the
heading rows) in place and warm-starts, so OSQP's factorisation pattern is reused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
from scipy import sparse

from pilot.geometry.bezier import BezierBasis

ACCEPTED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


@dataclass
class _Block:
    """A group of constraint rows: COO positions and where their values live."""

    start: int  # first row
    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray


def _block_rows(matrix: np.ndarray, groups: list[np.ndarray], weights: np.ndarray,
                start: int, keep_zeros: bool = False) -> tuple[np.ndarray, np.ndarray,
                                                               np.ndarray]:
    """Rows Σ_c w[k, c] · matrix[group_c] for every group (an n-row slice) and weight row k;
    returns (rows, cols, values) in COO order. Constant rows keep only their nonzeros;
    with ``keep_zeros`` (rows whose values change) the group's whole support is kept."""
    rows, cols, values = [], [], []
    r = start
    for group in groups:
        block = matrix[group]  # [n, N]
        support = np.flatnonzero(np.abs(block).sum(axis=0))
        for w in weights:
            v = w @ block[:, support]
            keep = np.ones(len(v), bool) if keep_zeros else np.abs(v) > 1e-12
            rows.append(np.full(keep.sum(), r))
            cols.append(support[keep])
            values.append(v[keep])
            r += 1
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(values)


@dataclass(frozen=True)
class _Layout:
    """What of the QP does not depend on the slot capacity: the sampling rows, the input
    cost's block of P, and the rows before the obstacle rows (read-only, shared)."""

    S: np.ndarray  # [H n, nu] position sampling
    p_u: np.ndarray  # [nu, nu]
    blocks: dict[str, _Block]  # eq, vel, acc, (speed), pos
    row: int  # the first row after them
    vel_count: int  # free velocity control points (each a group of polytope rows)
    acc_count: int
    pos_cols: np.ndarray
    pos_count: int
    speed: tuple | None  # (groups, supports, d1) with a minimum speed
    obs_support: list[np.ndarray]  # S_i's support, per sample


#: layouts by their inputs (an ``all``-mode expert rebuilds its QP most steps, each with the
#: same layout); a handful of entries in any run
_LAYOUTS: dict[tuple, _Layout] = {}


def _layout(basis: BezierBasis, sample_times: np.ndarray, lam_g: float, lam_u: float,
            velocity_normals: np.ndarray, acceleration_normals: np.ndarray,
            min_speed: float) -> _Layout:
    key = (basis.degree, basis.num_segments, basis.segment_duration, basis.dim,
           sample_times.tobytes(), lam_g, lam_u, velocity_normals.tobytes(),
           acceleration_normals.tobytes(), min_speed > 0)
    if key in _LAYOUTS:
        return _LAYOUTS[key]
    n, m = basis.dim, basis.degree
    S = basis.sampling_matrix(sample_times, 0)  # [H n, nu]
    accel = basis.sampling_matrix(sample_times, 2)
    p_u = 2.0 * (lam_g * S.T @ S + lam_u * accel.T @ accel)
    a_c, _ = basis.continuity_map(np.zeros(n), np.zeros(n), np.zeros(n))
    d1, d2 = basis.derivative_map(1), basis.derivative_map(2)

    def groups(count: int, skip: set[int]) -> list[np.ndarray]:
        return [np.arange(j * n, (j + 1) * n) for j in range(count) if j not in skip]

    # control points fixed by the initial state: v_0, v_1 and a_0 of segment 0, P_0..P_2
    vel_groups = groups(basis.num_segments * m, {0, 1})
    acc_groups = groups(basis.num_segments * (m - 1), {0})
    pos_cps = [j for j in range(basis.num_points) if j not in (0, 1, 2)]
    blocks: dict[str, _Block] = {}
    row = 0

    def add(name: str, rows, cols, values) -> None:
        nonlocal row
        blocks[name] = _Block(row, rows, cols, values)
        row = int(rows.max()) + 1

    eq_r, eq_c = np.nonzero(a_c)
    add("eq", eq_r, eq_c, a_c[eq_r, eq_c])
    add("vel", *_block_rows(d1, vel_groups, velocity_normals, row))
    add("acc", *_block_rows(d2, acc_groups, acceleration_normals, row))
    speed = None
    if min_speed > 0:
        typical = np.full((1, n), 1.0 / np.sqrt(n))  # a placeholder heading at setup
        add("speed", *_block_rows(d1, vel_groups, typical, row, keep_zeros=True))
        speed = (vel_groups, [np.flatnonzero(np.abs(d1[g]).sum(axis=0)) for g in vel_groups],
                 d1)
    pos_cols = np.array([j * n + c for j in pos_cps for c in range(n)])
    add("pos", row + np.arange(len(pos_cols)), pos_cols, np.ones(len(pos_cols)))
    supports = [np.flatnonzero(np.abs(S[i * n:(i + 1) * n]).sum(axis=0))
                for i in range(len(sample_times))]
    layout = _Layout(S, p_u, blocks, row, len(vel_groups), len(acc_groups), pos_cols,
                     len(pos_cps), speed, supports)
    if len(_LAYOUTS) >= 16:
        _LAYOUTS.clear()
    _LAYOUTS[key] = layout
    return layout


class ExpertQP:
    """Builds and solves the expert's QP; one instance per (basis, slot capacity)."""

    def __init__(self, basis: BezierBasis, sample_times: np.ndarray, slots, *,
                 weights: tuple[float, float, float, float], velocity_normals: np.ndarray,
                 velocity_bound: np.ndarray, acceleration_normals: np.ndarray,
                 acceleration_bound: np.ndarray, min_speed: float, max_iter: int,
                 eps: float) -> None:
        n, H = basis.dim, len(sample_times)
        #: int[H] obstacle slots per sample; ``slots`` (the largest) pads set_problem's arrays
        self.capacity = np.broadcast_to(np.asarray(slots, dtype=np.int64), (H,)).copy()
        self.basis, self.slots = basis, int(self.capacity.max())
        self.n, self.H = n, H
        nu = basis.num_variables
        self.nu, self.ns = nu, int(self.capacity.sum())
        #: where each sample's slots (and slacks) start among the ns
        self.slot_start = np.concatenate([[0], np.cumsum(self.capacity)[:-1]])
        lam_g, lam_u, lam_s1, lam_s2 = weights
        self.lam_g, self.lam_s1 = lam_g, lam_s1
        self.min_speed = float(min_speed)
        layout = _layout(basis, np.asarray(sample_times, float), lam_g, lam_u,
                         velocity_normals, acceleration_normals, self.min_speed)
        self.S = layout.S
        self.P = sparse.block_diag([sparse.csc_matrix(layout.p_u),
                                    2.0 * lam_s2 * sparse.identity(self.ns)],
                                   format="csc")
        self.P = sparse.triu(self.P, format="csc")
        blocks = dict(layout.blocks)
        row = layout.row
        if layout.speed is not None:
            self._speed_groups, self._speed_support, self._d1 = layout.speed

        def add(name: str, rows, cols, values) -> None:
            nonlocal row
            blocks[name] = _Block(row, rows, cols, values)
            row = int(rows.max()) + 1

        # obstacle rows: one per (i, slot): S_i's support, then the slot's slack
        obs_rows, obs_cols, obs_values = [], [], []
        self._obs_support = layout.obs_support
        typical = np.full(n, 1.0 / np.sqrt(n))  # a placeholder normal at setup
        for i in range(H):
            s_i = self.S[i * n:(i + 1) * n]
            support = self._obs_support[i]
            slot = self.slot_start[i] + np.arange(self.capacity[i])  # [K_i]
            obs_rows.append(np.repeat(row + slot, len(support) + 1))
            obs_cols.append(np.column_stack([np.broadcast_to(support, (len(slot), len(support))),
                                             nu + slot]).ravel())
            obs_values.append(np.tile(np.append(typical @ s_i[:, support], 1.0), len(slot)))
        add("obs", np.concatenate(obs_rows), np.concatenate(obs_cols),
            np.concatenate(obs_values))
        add("slack", row + np.arange(self.ns), nu + np.arange(self.ns), np.ones(self.ns))
        self.blocks, self.num_rows = blocks, row

        rows = np.concatenate([b.rows for b in blocks.values()])
        cols = np.concatenate([b.cols for b in blocks.values()])
        self._values = np.concatenate([b.values for b in blocks.values()])
        offsets = np.cumsum([0] + [len(b.rows) for b in blocks.values()])
        self._slices = {name: slice(offsets[i], offsets[i + 1])
                        for i, name in enumerate(blocks)}
        order = sparse.coo_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                                  shape=(row, nu + self.ns)).tocsc()
        self._csc_order = order.data.astype(np.int64) - 1  # COO index of each CSC entry
        # set up with representative, nonzero values: OSQP keeps this pattern and scales the
        # problem from these numbers; every step then overwrites the changing values
        pattern = order.copy()
        pattern.data = self._csc_values()

        self.l = np.full(row, -np.inf)
        self.u = np.full(row, np.inf)
        vel, acc = blocks["vel"], blocks["acc"]
        self.u[vel.start:vel.start + layout.vel_count * len(velocity_normals)] = np.tile(
            velocity_bound, layout.vel_count)
        self.u[acc.start:acc.start + layout.acc_count * len(acceleration_normals)] = np.tile(
            acceleration_bound, layout.acc_count)
        if self.min_speed > 0:
            s = blocks["speed"].start
            self.l[s:s + layout.vel_count] = self.min_speed
        self._pos_rows = slice(blocks["pos"].start, blocks["pos"].start + len(layout.pos_cols))
        self._pos_count = layout.pos_count
        sl = blocks["slack"].start
        self.l[sl:sl + self.ns] = 0.0
        self.q = np.concatenate([np.zeros(nu), np.full(self.ns, lam_s1)])

        self.solver = osqp.OSQP()
        self.solver.setup(self.P, self.q, pattern, self.l, self.u, max_iter=max_iter,
                          eps_abs=eps, eps_rel=eps, polishing=False, verbose=False,
                          warm_starting=True)
        self._pushed = False

    def _csc_values(self) -> np.ndarray:
        return self._values[self._csc_order]

    def set_problem(self, goal: np.ndarray, initial: np.ndarray, normals: np.ndarray,
                    offsets: np.ndarray, bounds_lo: np.ndarray, bounds_hi: np.ndarray,
                    headings: np.ndarray | None = None) -> None:
        """Load one step's data. Positions are relative to the vehicle (``p0`` = 0 in the
        initial rows), which keeps the problem well scaled.

        Args:
            goal: float[n] the goal of J_g (m), or float[H, n] one goal per sample time.
            initial: float[3n] (p0, v0, a0), the right-hand side of the initial rows of A_c.
            normals: float[H, K, n] unit half-space normals n_ik (0 for an unused slot;
                K = ``slots``, of which sample i reads its first ``capacity[i]``).
            offsets: float[H, K] right-hand sides d_s + n_ikᵀ p_ik (−inf for an unused slot).
            bounds_lo, bounds_hi: float[n] the box the free position control points keep to.
            headings: float[J, n] unit heading per free velocity point (minimum speed only).
        """
        n, H, K = self.n, self.H, self.capacity
        goals = np.tile(goal, H) if goal.ndim == 1 else goal.ravel()
        self.q[:self.nu] = -2.0 * self.lam_g * (self.S.T @ goals)
        eq = self.blocks["eq"].start
        self.l[eq:eq + 3 * n] = self.u[eq:eq + 3 * n] = initial
        rest = slice(eq + 3 * n, eq + 3 * n * self.basis.num_segments)
        self.l[rest] = self.u[rest] = 0.0
        values = [np.concatenate([normals[i, :K[i]]
                                  @ self.S[i * n:(i + 1) * n][:, self._obs_support[i]],
                                  np.ones((K[i], 1))], axis=1).ravel() for i in range(H)]
        self._values[self._slices["obs"]] = np.concatenate(values)
        obs = self.blocks["obs"].start
        self.l[obs:obs + self.ns] = np.concatenate([offsets[i, :K[i]] for i in range(H)])
        self.l[self._pos_rows] = np.tile(bounds_lo, self._pos_count)
        self.u[self._pos_rows] = np.tile(bounds_hi, self._pos_count)
        if self.min_speed > 0:
            rows = [h @ self._d1[g][:, s] for h, g, s in
                    zip(headings, self._speed_groups, self._speed_support, strict=True)]
            self._values[self._slices["speed"]] = np.concatenate(rows)
        self.solver.update(q=self.q, l=self.l, u=self.u, Ax=self._csc_values())

    def relax_bounds(self) -> None:
        """Drop the position-bound rows for the next solve (after an infeasible one: the
        vehicle near a bound, moving toward it, cannot always turn back in time)."""
        self.l[self._pos_rows], self.u[self._pos_rows] = -np.inf, np.inf
        self.solver.update(l=self.l, u=self.u)

    def solve(self, x0: np.ndarray | None = None, y0: np.ndarray | None = None):
        """Solve; returns (control points float[M, m+1, n] or None, OSQP info, x, y)."""
        if x0 is not None:
            self.solver.warm_start(x=x0, y=y0)
        result = self.solver.solve(raise_error=False)
        if result.info.status_val == osqp.SolverStatus.OSQP_SIGINT:
            # OSQP catches Ctrl-C itself during a solve: re-raise it, so that the run stops
            # instead of recording a braking fallback as if the solve had failed
            raise KeyboardInterrupt("OSQP solve interrupted")
        x = result.x
        ok = (result.info.status_val in ACCEPTED and x is not None
              and np.all(np.isfinite(x)))
        points = x[:self.nu].reshape(self.basis.shape) if ok else None
        return points, result.info, x, result.y
