"""NavRL's safety shield (``safeAction.cpp:getSafeAction``, docs/baselines.md): a
velocity-obstacle correction of the policy's velocity, on OSQP.

1. Cluster the rays' hit points (DBSCAN, ``min_points`` 2, radius ``cluster_radius_m``
   ≈ √0.2 m: upstream compares ε = 0.2 with a squared distance). Only real hits, and a true
   bounding box (upstream passes the no-hit end points too and swaps min/max updates).
2. Each cluster becomes a sphere: s = half the larger horizontal extent of its box (at
   least ``min_spread_m``; our reading of upstream's "spread"), centre = the box centre
   pushed s away from the drone horizontally, radius 1.5 s.
3. One velocity-obstacle plane per sphere (``getORCAPlane`` with a static obstacle, so the
   full correction u): n·(v − (v_pref + u)) ≥ 0, horizon τ = 2 s; inside a sphere the
   Δt = 0.05 s rule.
4. Height planes: if z + v_z τ leaves [z_min, z_max], v_z must point back.
5. Only when a plane reports the preferred velocity inside its obstacle (or a height plane
   is active), solve min ‖v − v_pref‖² + ρ Σ s_i² s.t. n_iᵀv + s_i ≥ n_iᵀ(v_pref + u_i),
   s_i ≥ 0, |v_k| ≤ ``speed_box`` — RVO2-3D's ``linearProgram3`` with the slack as its
   ``linearProgram4`` fallback. A solve that fails keeps v_pref and is counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import osqp
from scipy import sparse

from pilot.baselines.navrl.observation import NUM_RAYS
from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError

ACCEPTED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


@dataclass(frozen=True)
class ShieldConfig:
    """Attributes: time_horizon_s (τ), inside_dt_s (Δt), cluster_radius_m, min_points,
    min_spread_m, z_band_m (the height planes' band, m), slack_weight (ρ)."""

    time_horizon_s: float = bounded(
        2.0, ge=0.1, le=10, unit="s",
        note="from one 0.1 s decision to 10 s: beyond, every obstacle the 4 m rays see is an "
             "imminent one at 0.4 m/s")
    inside_dt_s: float = bounded(
        0.05, ge=0.01, le=1, unit="s",
        note="the time to leave an obstacle one is inside (upstream 0.05 s): the rule divides "
             "by it; beyond 1 s it no longer hurries")
    cluster_radius_m: float = bounded(
        math.sqrt(0.2), gt=0, le=4, unit="m",
        note="the rays' 4 m range: a wider radius joins every hit into one cluster")
    min_points: int = bounded(
        2, ge=1, le=NUM_RAYS, kind="definition",
        note="a cluster has a point, and no more points than the 144 rays have hits")
    min_spread_m: float = bounded(
        0.1, ge=0, le=2, unit="m",
        note="a sphere's radius is 1.5 × the spread: beyond 2 m one hit closes the arenas' "
             "1.3 m openings")
    z_band_m: tuple[float, float] = bounded(
        (0.7, 2.8), ge=0, le=100, unit="m",
        note="world z, from the ground to 100 m, above any flight band here (the quadrotor's: "
             "0.5–3 m)")
    slack_weight: float = bounded(
        1e4, gt=0, le=1e8, kind="computational",
        note="ρ against the velocity's unit weight: beyond 10⁸ the QP is ill-conditioned for "
             "OSQP")

    def __post_init__(self) -> None:
        check_domains(self)
        if not self.z_band_m[0] < self.z_band_m[1]:
            raise ConfigError(f"ShieldConfig.z_band_m needs low < high, got {self.z_band_m}")


@numba.njit(cache=True)
def components(adjacency):
    """int[K] connected-component labels (0, 1, … by first member) of a symmetric bool[K, K]
    adjacency: a breadth-first search from each unlabelled node in index order."""
    k = adjacency.shape[0]
    label = np.full(k, -1)
    queue = np.empty(k, dtype=np.int64)
    count = 0
    for start in range(k):
        if label[start] >= 0:
            continue
        label[start] = count
        head, tail = 0, 1
        queue[0] = start
        while head < tail:
            i = queue[head]
            head += 1
            for j in range(k):
                if adjacency[i, j] and label[j] < 0:
                    label[j] = count
                    queue[tail] = j
                    tail += 1
        count += 1
    return label


def clusters(points: np.ndarray, radius: float, min_points: int) -> list[np.ndarray]:
    """DBSCAN of float[N, 3] points: a list of int index arrays (each sorted, the list by
    first member), noise left out. Core points (≥ ``min_points`` within ``radius``, itself
    included) form the connected components; a border point joins its first core
    neighbour's."""
    if len(points) == 0:
        return []
    neighbours = np.linalg.norm(points[:, None] - points[None], axis=-1) <= radius
    core = neighbours.sum(axis=1) >= min_points
    label = np.full(len(points), -1)
    if core.any():
        core_label = components(neighbours[core][:, core])
        label[core] = core_label
        border = ~core & (neighbours[:, core].any(axis=1))
        label[border] = core_label[np.argmax(neighbours[border][:, core], axis=1)]
    found = [np.flatnonzero(label == c) for c in np.unique(label[label >= 0])]
    return sorted(found, key=lambda members: members[0])


def obstacle_spheres(hits_w: np.ndarray, position_w: np.ndarray, config: ShieldConfig
                     ) -> list[tuple[np.ndarray, float]]:
    """(centre float[3], radius) per cluster of hit points (m, world)."""
    spheres = []
    for members in clusters(hits_w, config.cluster_radius_m, config.min_points):
        pts = hits_w[members]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
        spread = max(float(np.max(hi[:2] - lo[:2])) / 2, config.min_spread_m)
        away = centre[:2] - np.asarray(position_w, float)[:2]
        norm = float(np.linalg.norm(away))
        if norm > 1e-9:
            centre = centre + np.append(away / norm * spread, 0.0)
        spheres.append((centre, 1.5 * spread))
    return spheres


def vo_plane(relative_w: np.ndarray, v_pref: np.ndarray, radius: float, config: ShieldConfig
             ) -> tuple[np.ndarray, np.ndarray, bool]:
    """The velocity-obstacle plane of one static sphere at ``relative_w`` (centre − drone):
    (normal n float[3], point v_pref + u float[3], in_vo). v is safe where n·(v − point) ≥ 0."""
    return _vo_plane(np.asarray(relative_w, float), np.asarray(v_pref, float), float(radius),
                     config.time_horizon_s, config.inside_dt_s)


@numba.njit(cache=True)
def _vo_plane(p, v, r, tau, inside_dt):
    dist_sq = p @ p
    if dist_sq <= r * r:  # inside: leave within Δt
        w = v - p / inside_dt
        wl = max(np.linalg.norm(w), 1e-9)
        n = w / wl
        return n, v + (r / inside_dt - wl) * n, True
    w = v - p / tau
    wl = np.linalg.norm(w)
    dot = w @ p
    if dot < 0 and dot * dot > r * r * wl * wl:  # the cut-off sphere
        n = w / max(wl, 1e-9)
        return n, v + (r / tau - wl) * n, np.linalg.norm(v * tau - p) < r
    side = v.copy()  # the cone's side; head-on (v ∥ p, no unique nearest side): turn left
    if np.linalg.norm(np.cross(p, v)) <= 1e-9 * math.sqrt(dist_sq) * np.linalg.norm(v):
        left = np.array([-p[1], p[0], 0.0])  # ẑ × p
        if np.linalg.norm(left) <= 1e-9:
            left = np.array([0.0, 1.0, 0.0])
        side = v + 1e-6 * left / np.linalg.norm(left)
    cross = np.cross(p, side)
    a, b = dist_sq, p @ side
    c = side @ side - (cross @ cross) / (dist_sq - r * r)
    t = (b + math.sqrt(max(b * b - a * c, 0.0))) / a
    w = side - t * p
    wl = max(np.linalg.norm(w), 1e-9)
    n = w / wl
    speed = np.linalg.norm(v)
    cos_angle = (p @ v) / (math.sqrt(dist_sq) * speed) if speed > 1e-9 else -1.0
    in_vo = math.acos(min(max(cos_angle, -1.0), 1.0)) < math.asin(r / math.sqrt(dist_sq))
    return n, v + (r * t - wl) * n, in_vo


@dataclass
class ShieldResult:
    velocity_w: np.ndarray
    active: bool  # the QP ran
    failed: bool  # it ran and did not solve (v_pref kept)
    obstacles: int


def shield(v_pref_w: np.ndarray, position_w: np.ndarray, hits_w: np.ndarray,
           speed_box: float, config: ShieldConfig) -> ShieldResult:
    """The shielded velocity (m/s, world) for the preferred one, given the rays' hit points
    float[K, 3] (m, world) and the per-axis speed bound (m/s)."""
    v_pref = np.asarray(v_pref_w, float)
    position = np.asarray(position_w, float)
    spheres = obstacle_spheres(np.asarray(hits_w, float).reshape(-1, 3), position, config)
    rows, bounds, active = [], [], False
    for centre, radius in spheres:
        n, point, in_vo = vo_plane(centre - position, v_pref, radius, config)
        rows.append(n)
        bounds.append(float(n @ point))
        active |= in_vo
    vz_lo, vz_hi = -speed_box, speed_box
    z_min, z_max = config.z_band_m
    if position[2] + v_pref[2] * config.time_horizon_s < z_min:
        vz_lo, active = 0.0, True
    if position[2] + v_pref[2] * config.time_horizon_s > z_max:
        vz_hi, active = 0.0, True
    if not active:
        return ShieldResult(v_pref, False, False, len(spheres))
    k = len(rows)
    # x = [v (3), s (k)]: ½xᵀPx + qᵀx = ½(2‖v‖² + 2ρ‖s‖²) − 2 v_prefᵀv (+ const)
    P = sparse.diags(np.concatenate([np.full(3, 2.0), np.full(k, 2.0 * config.slack_weight)]),
                     format="csc")
    q = np.concatenate([-2.0 * v_pref, np.zeros(k)])
    planes = np.hstack([np.array(rows).reshape(k, 3), np.eye(k)])
    A = sparse.csc_matrix(np.vstack([planes, np.eye(3 + k)]))
    lo = np.concatenate([bounds, [-speed_box, -speed_box, vz_lo], np.zeros(k)])
    hi = np.concatenate([np.full(k, np.inf), [speed_box, speed_box, vz_hi], np.full(k, np.inf)])
    solver = osqp.OSQP()
    solver.setup(P, q, A, lo, hi, verbose=False, eps_abs=1e-6, eps_rel=1e-6, polishing=True)
    result = solver.solve(raise_error=False)
    if result.info.status_val not in ACCEPTED or not np.all(np.isfinite(result.x)):
        return ShieldResult(v_pref, True, True, len(spheres))
    return ShieldResult(np.asarray(result.x[:3]), True, False, len(spheres))
