"""Occupancy from depth frames and odometry: the map that non-privileged planners build.

One design serves both baselines, as EGO-Planner's ``grid_map.cpp`` and NavRL's
``occupancyMap.cpp`` share it (docs/baselines.md): per frame, every pixel's ray is
traversed from its end back to the camera (Amanatides–Woo), its end voxel records a *hit*
(a return within ``max_ray_m``) or a *miss* (no return, or a ray truncated at
``max_ray_m``), the voxels it crosses record misses; each touched voxel then takes one
log-odds step — ``logit(p_hit)`` where hits ≥ misses, else ``logit(p_miss)`` — clamped to
``[logit(p_min), logit(p_max)]``. A voxel is occupied above ``logit(p_occ)``; the inflated
grid marks each occupied voxel's ``(2k+1)`` box and (EGO) every layer at or above the
virtual ceiling.

Queries follow upstream: **outside the map box is occupied, unknown is free**. Voxels that
leave the local update box around the camera are forgotten (reset to unknown).

Depth pixels: ``0`` (invalid) or beyond ``depth_max_m`` become free-space rays of length
``max_ray_m + 0.1`` (so, truncated, a miss); closer than ``depth_min_m`` are skipped.

``updates_per_frame``: upstream integrates at 20 Hz and needs ~6 consecutive hits before a
new obstacle counts as occupied (0.3 s); the harness renders at 10 Hz, so each frame is
applied twice by default to keep upstream's wall-clock latency (§2.3). 1 is the literal
per-frame rule.

Frames: world (x forward, y left, z up, m); the camera's optical frame is OpenCV's; the
camera pose is the body pose composed with :class:`CameraModel`'s extrinsics. Nothing here
reads the arena: the map sees depth and odometry only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numba
import numpy as np

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.frames import R_BODY_OPTICAL
from pilot.validation import coerce_options, field_vector


def logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@dataclass(frozen=True)
class MapConfig:
    """A map preset (upstream defaults, docs/baselines.md).

    Attributes:
        resolution_m: voxel edge (m).
        local_box_m: half-extent (x, y, z) of the box around the camera that is updated and
            remembered (m).
        inflation_voxels: (kx, ky, kz): each occupied voxel marks its (2k+1) box as inflated.
        ceiling_m: the virtual ceiling (m, world z; None: none): layers at or above it are
            inflated.
        depth_min_m, depth_max_m: the depth filter (m, z-depth).
        max_ray_m: rays are truncated here and record a miss at their end (m).
        skip_px, margin_px: use every ``skip_px``-th pixel, ignoring ``margin_px`` at the
            image border.
        p_hit, p_miss, p_min, p_max, p_occ: the occupancy probabilities.
        updates_per_frame: log-odds steps per depth frame (see the module doc).
    """

    resolution_m: float = bounded(
        0.1, ge=0.05, le=0.5, unit="m", kind="computational",
        note="29 B a voxel over the map box: 0.05 m is 0.2 GB for the quadrotor's 24 × 16 × "
             "2.5 m arena; beyond 0.5 m a voxel is wider than the gaps it must show")
    local_box_m: tuple[float, float, float] = bounded(
        (5.5, 5.5, 4.5), gt=0, le=100, unit="m",
        note="a half-extent of 100 m remembers the whole of any arena here (24 × 16 m)")
    inflation_voxels: tuple[int, int, int] = bounded(
        (1, 1, 1), ge=0, le=10, unit="voxels", kind="computational",
        note="each occupied voxel marks its (2k+1)³ box: 9261 voxels at 10")
    ceiling_m: float | None = bounded(
        2.9, ge=0, le=100, unit="m",
        note="world z, from the ground to 100 m, above any flight band here (the quadrotor's: "
             "0.5–3 m)")
    depth_min_m: float = bounded(
        0.2, ge=0, le=1, unit="m", note="no depth camera here has a minimum range over 1 m "
                                        "(the quadrotor's: 0.2 m)")
    depth_max_m: float = bounded(
        5.0, ge=1, le=30, unit="m",
        note="at least 1 m (the vehicle stops in 1.1 m from 3 m/s), at most the longest depth "
             "range here (the fixed-wing camera's 30 m)")
    max_ray_m: float = bounded(
        4.5, gt=0, le=30, unit="m",
        note="the longest depth range here (the fixed-wing camera's 30 m); each pixel's ray "
             "crosses max_ray ÷ resolution voxels")
    skip_px: int = bounded(
        1, ge=1, le=64, unit="px", note="the depth images here are 112 × 64 px: at 64 a frame "
                                        "reads two pixels")
    margin_px: int = bounded(
        1, ge=0, lt=32, unit="px", note="under half the 64 px image height: at 32 a frame "
                                        "reads no pixel")
    p_hit: float = bounded(0.65, gt=0.5, lt=1, kind="definition")
    p_miss: float = bounded(0.35, gt=0, lt=0.5, kind="definition")
    p_min: float = bounded(0.12, gt=0, lt=0.5, kind="definition")
    p_max: float = bounded(0.90, gt=0.5, lt=1, kind="definition")
    p_occ: float = bounded(0.80, gt=0, lt=1, kind="definition")
    updates_per_frame: int = bounded(
        2, ge=1, le=10, note="one 10 Hz frame standing for 10 of upstream's 20 Hz updates: "
                             "beyond, one frame saturates the log-odds clamp")

    def __post_init__(self) -> None:
        check_domains(self)
        if any(not isinstance(k, int) for k in self.inflation_voxels):
            raise ConfigError(f"map: inflation_voxels must be integers, got "
                              f"{self.inflation_voxels}")
        if not self.depth_min_m < self.depth_max_m:
            raise ConfigError("map: need depth_min_m < depth_max_m")
        if not (self.p_min < self.p_miss and self.p_min < self.p_occ < self.p_max):
            raise ConfigError(f"map: need p_min < p_miss and p_min < p_occ < p_max, got "
                              f"p_min={self.p_min}, p_miss={self.p_miss}, p_occ={self.p_occ}, "
                              f"p_max={self.p_max}")

    def replace(self, **changes) -> MapConfig:
        """A copy with ``changes`` (typed values or KEY=VALUE strings); an unknown key is
        one ConfigError naming the known ones."""
        return replace(self, **coerce_options(MapConfig, changes, "map"))


#: EGO-Planner's ``advanced_param.xml`` in the harness: 0.099 m inflation → 1 voxel, the
#: ceiling just under the 3 m band top.
EGO_MAP = MapConfig()
#: NavRL's ``mapping/sim/no_map.yaml``: robot 0.3 m → (2, 2, 2) voxels, no ceiling.
NAVRL_MAP = MapConfig(local_box_m=(5.0, 5.0, 5.0), inflation_voxels=(2, 2, 2), ceiling_m=None,
                      depth_min_m=0.5, depth_max_m=5.0, max_ray_m=5.0, p_hit=0.70,
                      p_max=0.97)


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics (px) and extrinsics of the depth camera the map integrates.

    Attributes:
        fx, fy, cx, cy: intrinsics; pixel (row v, col u) has its centre at (u, v).
        height, width: image size (rows, cols).
        translation_b: float[3] camera centre in the body frame (m).
        rotation_bo: float[3, 3] optical-to-body rotation.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    height: int
    width: int
    translation_b: tuple[float, float, float] = (0.08, 0.0, 0.0)
    rotation_bo: tuple[tuple[float, ...], ...] = tuple(map(tuple, R_BODY_OPTICAL))

    def pose(self, position_w: np.ndarray, rotation_wb: np.ndarray) -> tuple[np.ndarray,
                                                                            np.ndarray]:
        """Camera centre float[3] and optical-to-world rotation float[3, 3] of a body pose."""
        r_wb = np.asarray(rotation_wb, dtype=float)
        return (np.asarray(position_w, dtype=float) + r_wb @ np.asarray(self.translation_b),
                r_wb @ np.asarray(self.rotation_bo))


class VoxelMap:
    """A log-odds occupancy grid over a world box, integrated from depth frames.

    Args:
        lo, hi: float[3] the map box (m, world); outside it is occupied.
        camera: the depth camera's model.
        config: the preset (:data:`EGO_MAP`, :data:`NAVRL_MAP` or your own).

    Attributes:
        log_odds: float32[nx, ny, nz] per voxel (unknown: ``logit(p_min) - 0.01``).
        inflated: uint8[nx, ny, nz] 1 where occupied after inflation (and the ceiling).
        frames: depth frames integrated so far.
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray, camera: CameraModel,
                 config: MapConfig = EGO_MAP) -> None:
        self.lo = field_vector(lo, "map lo", 3)
        hi = field_vector(hi, "map hi", 3)
        if np.any(hi <= self.lo):
            raise ConfigError(f"map box needs lo < hi on each axis, got {self.lo} and {hi}")
        self.config, self.camera = config, camera
        self.resolution = float(config.resolution_m)
        self.dims = np.ceil((hi - self.lo) / self.resolution - 1e-9).astype(np.int64)
        self.hi = self.lo + self.dims * self.resolution
        self.log_min, self.log_max = logit(config.p_min), logit(config.p_max)
        self.log_occ, self.unknown = logit(config.p_occ), logit(config.p_min) - 0.01
        self.log_hit, self.log_miss = logit(config.p_hit), logit(config.p_miss)
        shape = tuple(int(d) for d in self.dims)
        self.log_odds = np.full(shape, self.unknown, dtype=np.float32)
        self.inflated = np.zeros(shape, dtype=np.uint8)
        self._hits = np.zeros(shape, dtype=np.int32)
        self._misses = np.zeros(shape, dtype=np.int32)
        self._end_stamp = np.zeros(shape, dtype=np.int32)
        self._ray_stamp = np.zeros(shape, dtype=np.int32)
        self._touched = np.zeros(self.log_odds.size, dtype=np.int64)  # unique voxels
        self._local: np.ndarray | None = None  # int64[2, 3] the last local box (voxel ids)
        self.frames = 0
        u, v = np.meshgrid(np.arange(camera.width), np.arange(camera.height))
        self._rays_o = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy,
                                 np.ones(u.shape)], -1).astype(np.float64)

    def integrate(self, depth_m: np.ndarray, position_w: np.ndarray,
                  rotation_wb: np.ndarray) -> None:
        """Fold one depth frame (float[H, W] z-depth, m; NaN/inf read as invalid) seen from
        a body pose (odometry) into the map."""
        depth = np.asarray(depth_m, dtype=np.float64)
        shape = (self.camera.height, self.camera.width)
        if depth.shape != shape:
            raise ConfigError(f"map: depth must have shape {shape}, got {depth.shape}")
        depth = np.where(np.isfinite(depth), depth, 0.0)
        origin, r_wo = self.camera.pose(position_w, rotation_wb)
        cfg = self.config
        half = np.asarray(cfg.local_box_m) / self.resolution
        centre = np.floor((origin - self.lo) / self.resolution)
        local = np.stack([np.maximum(centre - np.ceil(half), 0),
                          np.minimum(centre + np.ceil(half), self.dims - 1)]).astype(np.int64)
        self.frames += 1
        _integrate(depth, self._rays_o, origin, r_wo, self.lo, self.resolution, self.dims,
                   local, cfg.skip_px, cfg.margin_px, cfg.depth_min_m, cfg.depth_max_m,
                   cfg.max_ray_m, self.frames, self._end_stamp, self._ray_stamp, self._hits,
                   self._misses, self._touched, self.log_odds,
                   self.log_hit * cfg.updates_per_frame, self.log_miss * cfg.updates_per_frame,
                   self.log_min, self.log_max)
        previous = local if self._local is None else self._local
        _forget_outside(self.log_odds, previous, local, self.unknown)
        k = np.asarray(cfg.inflation_voxels, dtype=np.int64)
        ceiling = -1 if cfg.ceiling_m is None else int(
            np.floor((cfg.ceiling_m - self.lo[2]) / self.resolution + 1e-9))
        box = np.stack([np.minimum(previous[0], local[0]), np.maximum(previous[1], local[1])])
        _inflate(self.log_odds, self.inflated, box, local, k, self.log_occ, ceiling)
        self._local = local

    def index(self, points_w: np.ndarray) -> np.ndarray:
        """int64[N, 3] voxel indices of world points (may lie outside ``0..dims-1``)."""
        return np.floor((np.asarray(points_w, float).reshape(-1, 3) - self.lo)
                        / self.resolution).astype(np.int64)

    def is_inflated(self, points_w: np.ndarray) -> np.ndarray:
        """bool[N]: inflated-occupied (outside the map box: True; unknown: False)."""
        return query(self.inflated, self.lo, self.resolution,
                     np.asarray(points_w, float).reshape(-1, 3)).astype(bool)

    def is_occupied(self, points_w: np.ndarray) -> np.ndarray:
        """bool[N]: the raw occupancy (log-odds above ``logit(p_occ)``); outside: True."""
        return self._log_odds_above(points_w, self.log_occ, outside=True)

    def is_known(self, points_w: np.ndarray) -> np.ndarray:
        """bool[N]: the voxel has been observed (hit or miss) and not forgotten."""
        return self._log_odds_above(points_w, self.unknown + 1e-6, outside=False)

    def _log_odds_above(self, points_w: np.ndarray, threshold: float,
                        outside: bool) -> np.ndarray:
        idx = self.index(points_w)
        inside = np.all((idx >= 0) & (idx < self.dims), axis=1)
        out = np.full(len(idx), outside)
        i = idx[inside]
        out[inside] = self.log_odds[i[:, 0], i[:, 1], i[:, 2]] > threshold
        return out


@numba.njit(cache=True)
def query_one(inflated, lo, resolution, x, y, z):
    """1 where the world point (x, y, z) is inflated or outside the grid, else 0."""
    nx, ny, nz = inflated.shape
    ix = math.floor((x - lo[0]) / resolution)
    iy = math.floor((y - lo[1]) / resolution)
    iz = math.floor((z - lo[2]) / resolution)
    if ix < 0 or iy < 0 or iz < 0 or ix >= nx or iy >= ny or iz >= nz:
        return 1
    return inflated[ix, iy, iz]


@numba.njit(cache=True)
def query(inflated, lo, resolution, points):
    """uint8[N]: 1 where a world point's voxel is inflated or lies outside the grid."""
    out = np.empty(points.shape[0], dtype=np.uint8)
    for n in range(points.shape[0]):
        out[n] = query_one(inflated, lo, resolution, points[n, 0], points[n, 1], points[n, 2])
    return out


@numba.njit(cache=True)
def _record(flat, hit, hits, misses, touched, count):
    """Count a hit or miss at a flat voxel id; list the voxel the first time."""
    hf, mf = hits.reshape(-1), misses.reshape(-1)
    if hf[flat] == 0 and mf[flat] == 0:
        touched[count] = flat
        count += 1
    if hit:
        hf[flat] += 1
    else:
        mf[flat] += 1
    return count


@numba.njit(cache=True)
def _integrate(depth, rays_o, origin, r_wo, lo, res, dims, local, skip, margin, dmin, dmax,
               max_ray, stamp, end_stamp, ray_stamp, hits, misses, touched, log_odds,
               step_hit, step_miss, log_min, log_max):
    height, width = depth.shape
    nx, ny, nz = dims[0], dims[1], dims[2]
    hi = lo + dims * res
    ends, rays = end_stamp.reshape(-1), ray_stamp.reshape(-1)
    count = 0
    o0 = (origin[0] - lo[0]) / res
    o1 = (origin[1] - lo[1]) / res
    o2 = (origin[2] - lo[2]) / res
    for v in range(margin, height - margin, skip):
        for u in range(margin, width - margin, skip):
            d = depth[v, u]
            if d <= 0.0 or d > dmax:
                d = max_ray + 0.1
            elif d < dmin:
                continue
            p = np.empty(3)
            for a in range(3):
                p[a] = origin[a] + d * (r_wo[a, 0] * rays_o[v, u, 0] + r_wo[a, 1] * rays_o[v, u, 1]
                                        + r_wo[a, 2] * rays_o[v, u, 2])
            # clip to the map box along the ray (upstream's closetPointInMap)
            scale = 1.0
            for a in range(3):
                diff = p[a] - origin[a]
                if p[a] < lo[a] + 1e-6 * res and diff < 0:
                    scale = min(scale, (lo[a] + 1e-6 * res - origin[a]) / diff)
                elif p[a] > hi[a] - 1e-6 * res and diff > 0:
                    scale = min(scale, (hi[a] - 1e-6 * res - origin[a]) / diff)
            scale = max(scale, 0.0)
            length = 0.0
            for a in range(3):
                p[a] = origin[a] + scale * (p[a] - origin[a])
                length += (p[a] - origin[a]) ** 2
            length = math.sqrt(length)
            hit = scale >= 1.0
            if length > max_ray:
                for a in range(3):
                    p[a] = origin[a] + (p[a] - origin[a]) * max_ray / length
                hit = False
            e0 = (p[0] - lo[0]) / res
            e1 = (p[1] - lo[1]) / res
            e2 = (p[2] - lo[2]) / res
            ix, iy, iz = math.floor(e0), math.floor(e1), math.floor(e2)
            if ix < 0 or iy < 0 or iz < 0 or ix >= nx or iy >= ny or iz >= nz:
                continue
            flat = (ix * ny + iy) * nz + iz
            if ends[flat] == stamp:  # one ray per end voxel per frame
                continue
            ends[flat] = stamp
            count = _record(flat, hit, hits, misses, touched, count)
            # traverse from the end voxel back to the camera (Amanatides–Woo)
            g0, g1, g2 = o0 - e0, o1 - e1, o2 - e2
            tx, ty, tz = ix, iy, iz
            sx = 1 if g0 > 0 else -1
            sy = 1 if g1 > 0 else -1
            sz = 1 if g2 > 0 else -1
            dx = abs(1.0 / g0) if g0 != 0 else 1e30
            dy = abs(1.0 / g1) if g1 != 0 else 1e30
            dz = abs(1.0 / g2) if g2 != 0 else 1e30
            mx = ((tx + 1 - e0) if sx > 0 else (e0 - tx)) * dx
            my = ((ty + 1 - e1) if sy > 0 else (e1 - ty)) * dy
            mz = ((tz + 1 - e2) if sz > 0 else (e2 - tz)) * dz
            while True:
                if mx < my and mx < mz:
                    if mx > 1.0:
                        break
                    tx += sx
                    mx += dx
                elif my < mz:
                    if my > 1.0:
                        break
                    ty += sy
                    my += dy
                else:
                    if mz > 1.0:
                        break
                    tz += sz
                    mz += dz
                if tx < 0 or ty < 0 or tz < 0 or tx >= nx or ty >= ny or tz >= nz:
                    break
                f = (tx * ny + ty) * nz + tz
                count = _record(f, False, hits, misses, touched, count)
                if rays[f] == stamp:  # the rest of the way was traversed by another ray
                    break
                rays[f] = stamp
    lf = log_odds.reshape(-1)
    hf, mf = hits.reshape(-1), misses.reshape(-1)
    for n in range(count):
        f = touched[n]
        iz = f % nz
        iy = (f // nz) % ny
        ix = f // (ny * nz)
        if (local[0, 0] <= ix <= local[1, 0] and local[0, 1] <= iy <= local[1, 1]
                and local[0, 2] <= iz <= local[1, 2]):
            step = step_hit if hf[f] >= mf[f] else step_miss
            lf[f] = min(max(lf[f] + step, log_min), log_max)
        hf[f] = 0
        mf[f] = 0


@numba.njit(cache=True)
def _forget_outside(log_odds, previous, local, unknown):
    """Reset to unknown every voxel of the previous local box outside the current one."""
    for ix in range(previous[0, 0], previous[1, 0] + 1):
        for iy in range(previous[0, 1], previous[1, 1] + 1):
            for iz in range(previous[0, 2], previous[1, 2] + 1):
                if not (local[0, 0] <= ix <= local[1, 0] and local[0, 1] <= iy <= local[1, 1]
                        and local[0, 2] <= iz <= local[1, 2]):
                    log_odds[ix, iy, iz] = unknown


@numba.njit(cache=True)
def _inflate(log_odds, inflated, box, local, k, log_occ, ceiling):
    """Recompute the inflated grid over ``box`` (grown by k) from the occupied voxels of
    the local box, then mark the layers at or above ``ceiling`` (−1: none)."""
    nx, ny, nz = log_odds.shape
    lo0, lo1, lo2 = max(box[0, 0] - k[0], 0), max(box[0, 1] - k[1], 0), max(box[0, 2] - k[2], 0)
    hi0 = min(box[1, 0] + k[0], nx - 1)
    hi1 = min(box[1, 1] + k[1], ny - 1)
    hi2 = min(box[1, 2] + k[2], nz - 1)
    inflated[lo0:hi0 + 1, lo1:hi1 + 1, lo2:hi2 + 1] = 0
    for ix in range(local[0, 0], local[1, 0] + 1):
        for iy in range(local[0, 1], local[1, 1] + 1):
            for iz in range(local[0, 2], local[1, 2] + 1):
                if log_odds[ix, iy, iz] > log_occ:
                    for jx in range(max(ix - k[0], 0), min(ix + k[0], nx - 1) + 1):
                        for jy in range(max(iy - k[1], 0), min(iy + k[1], ny - 1) + 1):
                            for jz in range(max(iz - k[2], 0), min(iz + k[2], nz - 1) + 1):
                                inflated[jx, jy, jz] = 1
    if 0 <= ceiling < nz:
        inflated[local[0, 0]:local[1, 0] + 1, local[0, 1]:local[1, 1] + 1, ceiling:] = 1
