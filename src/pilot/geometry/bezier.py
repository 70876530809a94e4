"""Piecewise Bézier curves and their linear maps (paper eqs. 7–12).

A trajectory is ``M`` Bézier segments of degree ``m``, each of duration ``T_s`` seconds, in
``n`` dimensions. Its control points are an array ``float[M, m+1, n]``; the *stacked* vector
``U`` is that array flattened in C order, so ``U[(j*(m+1) + i)*n + k]`` is coordinate ``k`` of
control point ``i`` of segment ``j``. Every matrix here maps ``U`` to something linear in it;
a stacked output of ``T`` samples of an ``n``-vector is likewise ``[T*n]``, C order.

The scalar maps (over the ``M*(m+1)`` points, one coordinate) are built once and lifted to
``n`` dimensions by a Kronecker product with ``I_n``. ``pilot.geometry.bezier_torch`` turns the
same numpy matrices into torch tensors, so both backends use one source of numbers.

Units: positions in metres, times in seconds; derivative maps carry the ``1/T_s^d`` scaling,
so ``A_d U`` is in m/s (d = 1) or m/s² (d = 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from math import comb, factorial

import numpy as np


def bernstein(degree: int, s: np.ndarray) -> np.ndarray:
    """Bernstein basis ``b_{i,m}(s)`` at normalised times ``s ∈ [0, 1]``.

    Args:
        degree: ``m ≥ 0``.
        s: float[T] normalised times.
    Returns:
        float[T, m+1]; row ``t`` holds ``C(m,i) (1-s)^(m-i) s^i`` for ``i = 0..m``.
    """
    s = np.asarray(s, dtype=float)[:, None]
    i = np.arange(degree + 1)
    coeff = np.array([comb(degree, k) for k in i], dtype=float)
    return coeff * (1.0 - s) ** (degree - i) * s**i


def difference_matrix(degree: int, order: int) -> np.ndarray:
    """Forward-difference map from ``m+1`` control points to the ``m+1-d`` points of the
    ``d``-th derivative curve of one segment on the *normalised* time ``s``.

    The derivative curve is ``d^d b / ds^d = Σ_i Q_i b_{i,m-d}(s)`` with
    ``Q = m!/(m-d)! · Δ^d P`` (paper eqs. 9–10 with ``T = 1``).

    Returns:
        float[m+1-d, m+1] (``float[0, m+1]`` when ``d > m``).
    """
    if order < 0:
        raise ValueError(f"derivative order must be ≥ 0, got {order}")
    if order > degree:
        return np.zeros((0, degree + 1))
    diff = np.eye(degree + 1)
    for _ in range(order):
        diff = diff[1:] - diff[:-1]
    return factorial(degree) / factorial(degree - order) * diff


def de_casteljau(points: np.ndarray, s: float) -> np.ndarray:
    """Evaluate one Bézier segment at normalised time ``s`` by de Casteljau's recursion.

    An evaluation independent of the Bernstein basis (used to cross-check it).

    Args:
        points: float[m+1, n] control points.
        s: normalised time in [0, 1].
    Returns:
        float[n].
    """
    work = np.array(points, dtype=float)
    while len(work) > 1:
        work = (1.0 - s) * work[:-1] + s * work[1:]
    return work[0]


@dataclass(frozen=True)
class BezierBasis:
    """The shape of a piecewise Bézier trajectory and every linear map over its control points.

    Attributes:
        degree: ``m``, the degree of each segment.
        num_segments: ``M``.
        segment_duration: ``T_s`` in seconds.
        dim: ``n``, the spatial dimension (3 for the quadrotor, 2 for the fixed-wing).
    """

    degree: int = 5
    num_segments: int = 3
    segment_duration: float = 0.5
    dim: int = 3

    def __post_init__(self) -> None:
        if not isinstance(self.degree, int) or self.degree < 2:
            raise ValueError(f"degree must be an integer ≥ 2 (C² junctions), got {self.degree!r}")
        if not isinstance(self.num_segments, int) or self.num_segments < 1:
            raise ValueError(f"num_segments must be an integer ≥ 1, got {self.num_segments!r}")
        if not np.isfinite(self.segment_duration) or self.segment_duration <= 0:
            raise ValueError(f"segment_duration must be > 0 s, got {self.segment_duration!r}")
        if not isinstance(self.dim, int) or self.dim < 1:
            raise ValueError(f"dim must be an integer ≥ 1, got {self.dim!r}")

    @property
    def points_per_segment(self) -> int:
        return self.degree + 1

    @property
    def num_points(self) -> int:
        """``M·(m+1)``, the number of control points."""
        return self.num_segments * self.points_per_segment

    @property
    def num_variables(self) -> int:
        """``M·(m+1)·n``, the length of the stacked vector ``U``."""
        return self.num_points * self.dim

    @property
    def horizon(self) -> float:
        """``M·T_s`` in seconds."""
        return self.num_segments * self.segment_duration

    @property
    def shape(self) -> tuple[int, int, int]:
        """The control-point array shape ``(M, m+1, n)``."""
        return (self.num_segments, self.points_per_segment, self.dim)

    def lift(self, scalar_map: np.ndarray) -> np.ndarray:
        """Lift a map over control points (one coordinate) to ``n`` coordinates: ``A ⊗ I_n``."""
        return np.kron(scalar_map, np.eye(self.dim))

    def locate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and normalised time of each time, clamped to ``[0, M·T_s]``.

        Args:
            times: float[T] seconds from the trajectory start.
        Returns:
            (int[T] segment index in ``0..M-1``, float[T] normalised time in [0, 1]).
        """
        t = np.asarray(times, dtype=float).reshape(-1)
        if not np.all(np.isfinite(t)):
            raise ValueError("sample times must be finite")
        t = np.clip(t, 0.0, self.horizon)
        segment = np.minimum((t // self.segment_duration).astype(int), self.num_segments - 1)
        s = (t - segment * self.segment_duration) / self.segment_duration
        return segment, np.clip(s, 0.0, 1.0)

    def scalar_sampling_matrix(self, times: np.ndarray, order: int = 0) -> np.ndarray:
        """Map from control points (one coordinate) to the ``d``-th derivative at ``times``.

        Returns:
            float[T, M·(m+1)]; times beyond the horizon clamp to its end.
        """
        segment, s = self.locate(times)
        m, T_s = self.degree, self.segment_duration
        out = np.zeros((len(s), self.num_points))
        if order > m:
            return out
        rows = bernstein(m - order, s) @ difference_matrix(m, order) / T_s**order
        for r, j in enumerate(segment):
            out[r, j * (m + 1) : (j + 1) * (m + 1)] = rows[r]
        return out

    def sampling_matrix(self, times: np.ndarray, order: int = 0) -> np.ndarray:
        """Map from stacked ``U`` to the stacked ``d``-th derivative at ``times``.

        Returns:
            float[T·n, M·(m+1)·n]; ``(S @ U).reshape(T, n)`` is position (d = 0, m),
            velocity (d = 1, m/s) or acceleration (d = 2, m/s²) at each time.
        """
        return self.lift(self.scalar_sampling_matrix(times, order))

    def scalar_derivative_map(self, order: int) -> np.ndarray:
        """Block-diagonal map from control points to the control points of the ``d``-th
        derivative curve of every segment, in physical units (``1/T_s^d``): paper eq. (11).

        Returns:
            float[M·(m+1-d), M·(m+1)].
        """
        block = difference_matrix(self.degree, order) / self.segment_duration**order
        return np.kron(np.eye(self.num_segments), block)

    def derivative_map(self, order: int) -> np.ndarray:
        """``A_d`` over stacked ``U``: float[M·(m+1-d)·n, M·(m+1)·n]. By the convex-hull
        property, bounding ``A_d U`` bounds the ``d``-th derivative of the whole curve."""
        return self.lift(self.scalar_derivative_map(order))

    @cached_property
    def _scalar_continuity_matrix(self) -> np.ndarray:
        m = self.degree
        rows = []
        for order in range(3):  # the initial position, velocity and acceleration
            start = np.zeros(self.num_points)
            start[: m + 1] = self._end_row(order, end=0)
            rows.append(start)
        for j in range(self.num_segments - 1):  # C⁰, C¹, C² at each junction
            for order in range(3):
                row = np.zeros(self.num_points)
                row[j * (m + 1) : (j + 1) * (m + 1)] = self._end_row(order, end=-1)
                row[(j + 1) * (m + 1) : (j + 2) * (m + 1)] = -self._end_row(order, end=0)
                rows.append(row)
        return np.array(rows)

    def _end_row(self, order: int, end: int) -> np.ndarray:
        """The ``d``-th derivative (physical units) at a segment's start (end=0) or end (-1)."""
        return difference_matrix(self.degree, order)[end] / self.segment_duration**order

    def continuity_map(
        self,
        position0: np.ndarray,
        velocity0: np.ndarray,
        acceleration0: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Equality constraints ``A_c U = c`` (paper eq. 12).

        The first ``3n`` rows fix the initial position (m), velocity (m/s) and acceleration
        (m/s²); then ``3n`` rows per junction equate position, velocity and acceleration of the
        end of segment ``j`` and the start of segment ``j+1`` (C²).

        Args:
            position0, velocity0, acceleration0: float[n] initial state, same frame as ``U``.
        Returns:
            (A_c: float[3n·M, M·(m+1)·n], c: float[3n·M]).
        """
        initial = [np.asarray(x, dtype=float).reshape(-1) for x in (position0, velocity0,
                                                                   acceleration0)]
        for name, x in zip(("position0", "velocity0", "acceleration0"), initial, strict=True):
            if x.shape != (self.dim,):
                raise ValueError(f"{name} must have shape ({self.dim},), got {x.shape}")
            if not np.all(np.isfinite(x)):
                raise ValueError(f"{name} must be finite, got {x}")
        c = np.zeros(3 * self.dim * self.num_segments)
        c[: 3 * self.dim] = np.concatenate(initial)
        return self.lift(self._scalar_continuity_matrix), c


def fit_positions(basis: BezierBasis, times: np.ndarray, positions: np.ndarray,
                  position0: np.ndarray | None = None) -> np.ndarray:
    """Least-squares control points through sampled positions, optionally pinning the start.

    Args:
        basis: the trajectory shape (its ``dim`` is ``n``).
        times: float[T] seconds from the start, T ≥ number of free control points.
        positions: float[T, n] positions (m) to pass near.
        position0: float[n], when given the first control point equals it exactly.
    Returns:
        float[M, m+1, n] control points.
    """
    s = basis.scalar_sampling_matrix(times, 0)  # [T, M(m+1)]
    target = np.asarray(positions, dtype=float)
    if position0 is None:
        points = np.linalg.lstsq(s, target, rcond=None)[0]
    else:
        p0 = np.asarray(position0, dtype=float)
        rest = np.linalg.lstsq(s[:, 1:], target - np.outer(s[:, 0], p0), rcond=None)[0]
        points = np.vstack([p0[None], rest])
    return points.reshape(basis.shape)


class PiecewiseBezier:
    """A piecewise Bézier trajectory.

    Args:
        control_points: float[M, m+1, n] in metres (any frame; outputs are in the same frame).
        segment_duration: ``T_s`` in seconds.

    Evaluation methods take float[T] times in seconds from the trajectory start (or a
    scalar) and return float[T, n] (or float[n]); times outside ``[0, M·T_s]`` clamp.
    """

    def __init__(self, control_points: np.ndarray, segment_duration: float) -> None:
        points = np.array(control_points, dtype=float)
        if points.ndim != 3:
            raise ValueError(f"control_points must be [M, m+1, n], got shape {points.shape}")
        if not np.all(np.isfinite(points)):
            raise ValueError("control_points must be finite")
        M, m1, n = points.shape
        self.basis = BezierBasis(m1 - 1, M, float(segment_duration), n)
        self.control_points = points
        self.control_points.setflags(write=False)

    @property
    def horizon(self) -> float:
        return self.basis.horizon

    @property
    def stacked(self) -> np.ndarray:
        """The stacked vector ``U``: float[M·(m+1)·n]."""
        return self.control_points.reshape(-1)

    def derivative(self, times: np.ndarray | float, order: int) -> np.ndarray:
        """The ``order``-th time derivative at ``times`` (m, m/s, m/s², m/s³)."""
        scalar = np.ndim(times) == 0
        segment, s = self.basis.locate(np.atleast_1d(times))
        m, T_s = self.basis.degree, self.basis.segment_duration
        if order > m:
            out = np.zeros((len(s), self.basis.dim))
        else:
            diff_points = np.einsum("dk,jkn->jdn", difference_matrix(m, order),
                                    self.control_points)  # [M, m+1-d, n]
            weights = bernstein(m - order, s)  # [T, m+1-d]
            out = np.einsum("td,tdn->tn", weights, diff_points[segment]) / T_s**order
        return out[0] if scalar else out

    def position(self, times: np.ndarray | float) -> np.ndarray:
        return self.derivative(times, 0)

    def velocity(self, times: np.ndarray | float) -> np.ndarray:
        return self.derivative(times, 1)

    def acceleration(self, times: np.ndarray | float) -> np.ndarray:
        return self.derivative(times, 2)

    def jerk(self, times: np.ndarray | float) -> np.ndarray:
        return self.derivative(times, 3)

    def __repr__(self) -> str:
        b = self.basis
        return (f"PiecewiseBezier(M={b.num_segments}, m={b.degree}, n={b.dim}, "
                f"T_s={b.segment_duration} s)")
