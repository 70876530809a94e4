"""Inner polyhedral approximations of norm balls, for the velocity and acceleration bounds.

``{x : d_kᵀ x ≤ r · b_k}`` lies inside ``‖x‖ ≤ r``. In 2-D it is the regular N-gon
(b_k = cos(π/N)); in 3-D a prism: the N-gon horizontally, capped at ±ζ r vertically, with
b_k = cos(π/N) √(1 − ζ²) on the sides, so its corners lie on the sphere. Few facets keep
the QP well conditioned for OSQP (a geodesic polytope with ~80 facets per control point
made it take thousands of iterations).
"""

from __future__ import annotations

import math

import numpy as np


def inner_polytope(dim: int, directions: int,
                   vertical_fraction: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    """Facet normals float[F, dim] and bounds float[F] of the inner polytope of the unit ball.

    Args:
        dim: 2 or 3.
        directions: N, the facets around the vertical axis.
        vertical_fraction: ζ, the 3-D prism's half-height as a fraction of the radius.
    """
    azimuth = 2 * math.pi * np.arange(directions) / directions
    ring = np.column_stack([np.cos(azimuth), np.sin(azimuth)])
    side = math.cos(math.pi / directions)
    if dim == 2:
        return ring, np.full(directions, side)
    if dim != 3:
        raise ValueError(f"polytopes are built in 2 or 3 dimensions, not {dim}")
    if not 0 < vertical_fraction < 1:
        raise ValueError(f"vertical_fraction must be in (0, 1), got {vertical_fraction}")
    normals = np.vstack([np.column_stack([ring, np.zeros(directions)]),
                         [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    bounds = np.concatenate([np.full(directions, side * math.sqrt(1 - vertical_fraction**2)),
                             [vertical_fraction, vertical_fraction]])
    return normals, bounds


def project_into(x: np.ndarray, normals: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Scale ``x`` toward 0 until it satisfies normals x ≤ bounds."""
    worst = float(np.max(normals @ x / bounds))
    return x if worst <= 1.0 else x / worst


def largest_step(x: np.ndarray, w: np.ndarray, normals: np.ndarray,
                 bound: np.ndarray) -> float:
    """The largest s ∈ [0, 1] with normals (x + s w) ≤ bound, for x inside."""
    rate = normals @ w
    slack = bound - normals @ x
    limits = np.where(rate > 1e-12, slack / np.where(rate > 1e-12, rate, 1.0), np.inf)
    return float(np.clip(limits.min(initial=1.0), 0.0, 1.0))
