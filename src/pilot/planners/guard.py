"""The student's depth guard (``guard``, on by default for ``pilot`` on the quadrotor): a
plan is checked against what the camera has seen before it is flown.

Non-privileged: the guard knows only the observations. It keeps the valid depth points of
the last ``GUARD_FRAMES`` frames (every ``GUARD_STRIDE``-th pixel row and column), carried
into the world frame by the odometry pose each frame came with (:class:`ObservedPoints`; a
short-lived local point set, 1 s at 10 Hz). Each step, the plan the limits projection made
(:mod:`pilot.planners.limits`) is sampled at ``GUARD_SAMPLES`` times over its horizon, and
each sample's distance to the nearest observed point is its clearance. The plan needs

    clearance(t_j) ≥ d_need = min(r + margin, c_0)   at every sample t_j,

with r the vehicle radius, ``margin`` the ``guard_margin_m`` option and c_0 the vehicle's
own clearance now (already inside the margin, a plan may not close in further, but may fly
on: a rule of r + margin alone would hold the vehicle where it is for good).

- A plan that keeps it is flown unchanged.
- One that does not is **repaired**: the projection QP is solved again (from the network's
  plan) with a half-space per sample that lies within ``BAND_M`` of an observed point,
  n_jᵀ p(t_j) ≥ n_jᵀ o_j + d_need + ``EXTRA_M``, n_j = (p̄_j − o_j)/‖p̄_j − o_j‖, o_j the
  observed point nearest the sample p̄_j of the plan being repaired — the expert's
  construction (eq. 16–17) on observed points instead of privileged ones. Where p̄_j lies
  behind o_j as the camera saw it (a plan through a surface), n_j points from o_j toward
  the camera centre it was seen from, the side known to be free. The repaired plan is
  checked again, against its own nearest points, up to ``REPAIR_ROUNDS`` linearisations;
  the first that passes flies (the event ``guard_repair``).
- Otherwise the vehicle **brakes**: a stop along its start velocity at the acceleration
  limit, fitted as a plan and projected into the limits with the last repair's half-spaces,
  so that it also bends away (the event ``guard_brake``). A frame that holds no
  information at all (every pixel invalid: blinded, or nothing but dropouts) brakes too —
  the guard cannot vouch for a plan it has no depth for; a frame of nothing but no-returns
  (open space to the camera's range) is information and passes.
- Where not even the stop keeps d_need, the step also counts as ``guard_short``: the stop
  flies if it keeps at least r from every observed point, else whichever plan tried keeps
  the most (a stop straight on can be worse than the turn it replaces).

The events are counted per trial by the episode log. The guard needs a vehicle that can
stop (the quadrotor): the fixed-wing's minimum speed leaves it no braking plan.
"""

from __future__ import annotations

import numba
import numpy as np

from pilot.errors import ConfigError
from pilot.geometry.bezier import fit_positions
from pilot.planners.base import EpisodeContext, Observation
from pilot.planners.limits import DynamicProjection
from pilot.sensors.depth import DepthCamera

GUARD_FRAMES = 10  # frames of observed points kept (s × 10 Hz)
GUARD_STRIDE = 2  # every 2nd pixel row and column: 1.6° apart at 64 × 112 (3 cm at 1 m)
GUARD_SAMPLES = 30  # check times over the horizon (0.05 s apart over 1.5 s: 15 cm at 3 m/s)
BAND_M = 1.0  # samples this much beyond d_need of their nearest point get no half-space
REPAIR_ROUNDS = 2  # linearisations tried before the brake
TOLERANCE_M = 1e-3  # a sample this far inside d_need still passes (OSQP's eps)
EXTRA_M = 0.02  # the half-spaces ask this much beyond d_need: the linearisation's and OSQP's
# give (a repair that kept d_need exactly missed it by 2–4 mm at the nearest points)


@numba.njit(cache=True, fastmath=False)
def nearest_points(samples: np.ndarray, points: np.ndarray, reach: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """For each sample float[J, 3] (m, world), the distance to the nearest of ``points``
    float[N, 3] (NaN rows skipped) and that point's row: (float[J], int[J]); inf and −1
    where no point lies within ``reach`` (m) of the samples' bounding box."""
    J = samples.shape[0]
    best = np.full(J, np.inf)
    index = np.full(J, -1, np.int64)
    lo = np.empty(3)
    hi = np.empty(3)
    for d in range(3):
        lo[d] = samples[:, d].min() - reach
        hi[d] = samples[:, d].max() + reach
    for i in range(points.shape[0]):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        # NaN fails every comparison, so an invalid pixel's row is skipped here too
        if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]):
            continue
        for j in range(J):
            dx, dy, dz = x - samples[j, 0], y - samples[j, 1], z - samples[j, 2]
            d2 = dx * dx + dy * dy + dz * dz
            if d2 < best[j]:
                best[j] = d2
                index[j] = i
    return np.sqrt(best), index


class ObservedPoints:
    """The world points of the last ``frames`` depth frames: a ring float[frames·h·w, 3] (m,
    world; NaN where a pixel was invalid or had no return, and where no frame is yet)."""

    def __init__(self, camera: DepthCamera, frames: int = GUARD_FRAMES,
                 stride: int = GUARD_STRIDE) -> None:
        self.camera, self.stride = camera, stride
        h, w = (-(-side // stride) for side in camera.shape)
        self.points_w = np.full((frames, h * w, 3), np.nan)
        #: float[frames, 3] the camera centre each frame was seen from (m, world)
        self.origins_w = np.zeros((frames, 3))
        self._next = 0

    def add(self, depth_m: np.ndarray, position_w: np.ndarray, rotation_wb: np.ndarray
            ) -> bool:
        """Store one frame's points, seen from the odometry pose (``position_w``, m;
        ``rotation_wb``); returns whether the frame held any information (a pixel with a
        depth, or with no return within range)."""
        slot = self._next % len(self.points_w)
        self.points_w[slot] = self.camera.unproject(depth_m, position_w, rotation_wb,
                                                    self.stride)
        self.origins_w[slot] = self.camera.pose(position_w, rotation_wb)[0]
        self._next += 1
        z = depth_m[::self.stride, ::self.stride]
        return bool(np.any(np.isfinite(z) & (z > 0)))

    @property
    def flat(self) -> np.ndarray:
        """float[frames·h·w, 3] every stored point (NaN rows: none)."""
        return self.points_w.reshape(-1, 3)

    def origin_of(self, index: np.ndarray) -> np.ndarray:
        """float[J, 3] the camera centre the points of :attr:`flat` rows ``index`` were seen
        from."""
        return self.origins_w[index // self.points_w.shape[1]]


class DepthGuard:
    """Checks, repairs or replaces each student plan (see the module docstring).

    Args:
        context: the trial's context (its basis, limits and vehicle radius).
        projection: the student's limits projection, built with ``guard_times=``
            :attr:`times`.
        depth_shape: (rows, cols) of the observation's depth frames.
        margin_m: the clearance asked beyond the vehicle radius (m).
    """

    def __init__(self, context: EpisodeContext, projection: DynamicProjection,
                 depth_shape: tuple[int, int], margin_m: float) -> None:
        if context.min_speed > 0 or context.basis.dim != 3:
            raise ConfigError(f"guard=true needs a vehicle that can brake to a stop (the "
                              f"quadrotor), not the {context.platform}")
        self.context, self.projection = context, projection
        self.required_m = context.vehicle_radius_m + margin_m
        camera = DepthCamera.for_platform(context.platform, height=depth_shape[0],
                                          width=depth_shape[1])
        self.observed = ObservedPoints(camera)
        b = context.basis
        self.sampling = projection.guard_sampling  # [J, M(m+1)] at :func:`guard_times`
        self._fit_times = np.linspace(0.0, b.horizon, 4 * b.num_points)

    def clearances(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(samples float[J, 3], clearance float[J] (m), index int[J]) of the plan
        ``points`` (float[M, m+1, 3], world) against the observed points: each sample's
        distance to its nearest one, and that one's row of ``observed.flat``; inf and −1
        where none lies within reach."""
        samples = self.sampling @ points.reshape(-1, 3)
        distance, index = nearest_points(samples, self.observed.flat,
                                         self.required_m + BAND_M)
        return samples, distance, index

    def need(self, position: np.ndarray) -> float:
        """d_need (m): r + margin, or the vehicle's clearance now where that is less."""
        here, _ = nearest_points(position[None], self.observed.flat, self.required_m)
        return min(self.required_m, float(here[0]))

    def apply(self, network: np.ndarray, projected: np.ndarray, observation: Observation,
              v0: np.ndarray, a0: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """The plan to fly and its events ([], or ``guard_repair`` / ``guard_brake``, and
        ``guard_short`` where nothing available keeps d_need).

        Args:
            network: float[M, m+1, 3] the network's plan (world, m): the repair's target.
            projected: the same projected into the limits: the plan checked.
            observation: this step's (its newest depth frame joins the observed points).
            v0, a0: float[3] the start state the projection used (m/s, m/s²; world).
        """
        position = observation.position_w
        informative = self.observed.add(observation.depth_m[-1], position,
                                        observation.rotation_wb)
        if not informative:
            return self.brake(position, v0, a0), ["guard_brake"]
        need = self.need(position)
        tried = []  # (least clearance, plan, event) of the plans that miss d_need
        plan, event, halfspaces = projected, None, None
        for attempt in range(REPAIR_ROUNDS + 1):
            samples, clearance, index = self.clearances(plan)
            if np.all(clearance >= need - TOLERANCE_M):
                return plan, [] if event is None else [event]
            tried.append((float(clearance.min()), plan, event))
            if attempt == REPAIR_ROUNDS:
                break
            halfspaces = self.halfspaces(samples, clearance, index, need)
            plan, event = self.projection.repair(network, position, v0, a0,
                                                 *halfspaces), "guard_repair"
            if plan is None:
                break
        stop = self.brake(position, v0, a0, halfspaces)
        braking = (float(self.clearances(stop)[1].min()), stop, "guard_brake")
        if braking[0] >= need - TOLERANCE_M:
            return stop, ["guard_brake"]
        # nothing keeps d_need: the stop where it touches nothing observed, else whichever
        # plan keeps the most (a stop straight on can be worse than the turn it replaces)
        if braking[0] < self.context.vehicle_radius_m:
            braking = max([*tried, braking], key=lambda candidate: candidate[0])
        _, plan, event = braking
        return plan, [e for e in (event, "guard_short") if e is not None]

    def halfspaces(self, samples: np.ndarray, clearance: np.ndarray, index: np.ndarray,
                   need: float) -> tuple[np.ndarray, np.ndarray]:
        """(normals float[J, 3], offsets float[J]): nᵀ p(t_j) ≥ nᵀ o_j + d_need + EXTRA_M for
        the samples within ``BAND_M`` of their nearest point o_j (the others: n = 0).

        n_j points from o_j to the sample, as the expert's; where the sample lies behind o_j
        as the camera saw it (a plan through a surface), toward the camera centre o_j was
        seen from instead — the side of o_j known to be free."""
        close = (clearance < need + BAND_M) & (index >= 0)
        nearest = self.observed.flat[np.where(close, index, 0)]
        away = samples - nearest
        seen_from = self.observed.origin_of(np.where(close, index, 0)) - nearest
        behind = np.einsum("jn,jn->j", away, seen_from) <= 0.0
        away[behind] = seen_from[behind]
        length = np.linalg.norm(away, axis=1)
        close &= length > 1e-9
        normals = np.where(close[:, None], away / np.where(close, length, 1.0)[:, None], 0.0)
        offsets = np.einsum("jn,jn->j", normals, nearest) + need + EXTRA_M
        return normals, offsets

    def brake(self, position: np.ndarray, v0: np.ndarray, a0: np.ndarray,
              halfspaces: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """A stop along v0 at the acceleration limit (then a hold), fitted and projected into
        the limits from (v0, a0) — with the last repair's ``halfspaces`` where there was one,
        so that the stop also bends away from what is seen; float[M, m+1, 3] (world, m).
        Where the QP fails, the projection alone, and where that fails, the fit itself."""
        speed = float(np.linalg.norm(v0))
        a_max = self.context.max_acceleration
        tau = np.minimum(self._fit_times, speed / a_max)[:, None]
        heading = v0 / speed if speed > 0 else np.zeros(3)
        samples = position + v0 * tau - 0.5 * a_max * heading * tau**2
        stop = fit_positions(self.context.basis, self._fit_times, samples, position)
        plan = None
        if halfspaces is not None:
            plan = self.projection.repair(stop, position, v0, a0, *halfspaces)
        if plan is None:
            plan = self.projection.project(stop, position, v0, a0)
        return stop if plan is None else plan


def guard_times(horizon_s: float) -> np.ndarray:
    """float[GUARD_SAMPLES] the check times (s): evenly over (0, horizon]."""
    return np.linspace(horizon_s / GUARD_SAMPLES, horizon_s, GUARD_SAMPLES)
