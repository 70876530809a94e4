"""Numba kernels: exact signed distance and ray intersection of packed primitives.

Primitives are packed as ``kinds: int64[N]`` and ``params: float64[N, 15]``:

- ``CYLINDER`` (finite, capped, any axis): centre (3), unit axis (3), radius, half-height
  (the rest unused);
- ``BOX`` (any orientation): centre (3), half-sizes (3), the world-to-box rotation R_bw
  row by row (9): a point's box coordinates are R_bw (p − centre).

``lo, hi: float64[N, 3]`` are each primitive's world axis-aligned bounding box. All values
are world-frame metres. Ray directions must be unit vectors; distances are along the ray.

Kernels elsewhere (:mod:`pilot.sim.flight`, :mod:`pilot.sim.navrl_vector`) inline these, and
numba's on-disk cache of a caller is keyed on the caller's file only: after editing this
file in a checkout, delete the ``*.nbi`` / ``*.nbc`` files under ``src/pilot`` (an install
gets fresh ones). ``tests/sim/test_episode.py`` fails on such a stale cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from pilot.threads import parallel

CYLINDER = 0
BOX = 1
PARAM_WIDTH = 15
EDGE_TOLERANCE_M = 1e-9  # rays grazing an edge count as hits despite rounding
# Each batch kernel has a serial and a parallel (prange) form; the parallel one runs only
# when threads are allowed (pilot.threads) and the batch is at least its crossover, the
# smallest size at which it beat the serial form on an idle machine
# (benchmarks/bench_load.py, "crossover"; a test holds these to the committed result).
SDF_PARALLEL_MIN = 64  # points
RAYS_PARALLEL_MIN = 64  # rays
RENDER_PARALLEL_MIN = 1008  # pixels


@njit(cache=True, inline="always")
def _sdf_one(kind, prm, px, py, pz):
    dx, dy, dz = px - prm[0], py - prm[1], pz - prm[2]
    if kind == CYLINDER:
        along = dx * prm[3] + dy * prm[4] + dz * prm[5]
        rx, ry, rz = dx - along * prm[3], dy - along * prm[4], dz - along * prm[5]
        qa = math.sqrt(rx * rx + ry * ry + rz * rz) - prm[6]
        qb = abs(along) - prm[7]
        oa, ob = max(qa, 0.0), max(qb, 0.0)
        return min(max(qa, qb), 0.0) + math.sqrt(oa * oa + ob * ob)
    qx = abs(prm[6] * dx + prm[7] * dy + prm[8] * dz) - prm[3]
    qy = abs(prm[9] * dx + prm[10] * dy + prm[11] * dz) - prm[4]
    qz = abs(prm[12] * dx + prm[13] * dy + prm[14] * dz) - prm[5]
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    return min(max(qx, max(qy, qz)), 0.0) + math.sqrt(ox * ox + oy * oy + oz * oz)


@njit(cache=True, inline="always")
def _ray_one(kind, prm, ox, oy, oz, dx, dy, dz):
    """Distance along the unit ray to the first surface hit; 0 if the origin is inside;
    inf for a miss."""
    if _sdf_one(kind, prm, ox, oy, oz) <= 0.0:
        return 0.0
    px, py, pz = ox - prm[0], oy - prm[1], oz - prm[2]
    best = math.inf
    if kind == CYLINDER:
        ax, ay, az, r, hh = prm[3], prm[4], prm[5], prm[6], prm[7]
        along_o = px * ax + py * ay + pz * az
        along_d = dx * ax + dy * ay + dz * az
        opx, opy, opz = px - along_o * ax, py - along_o * ay, pz - along_o * az
        dpx, dpy, dpz = dx - along_d * ax, dy - along_d * ay, dz - along_d * az
        a = dpx * dpx + dpy * dpy + dpz * dpz
        b = opx * dpx + opy * dpy + opz * dpz  # half of the usual B
        c = opx * opx + opy * opy + opz * opz - r * r
        if a > 1e-18:
            disc = b * b - a * c
            if disc >= 0.0:
                root = math.sqrt(disc)
                for t in ((-b - root) / a, (-b + root) / a):
                    if 0.0 <= t < best and abs(along_o + t * along_d) <= hh + EDGE_TOLERANCE_M:
                        best = t
        if abs(along_d) > 1e-18:
            for cap in (-hh, hh):
                t = (cap - along_o) / along_d
                if 0.0 <= t < best:
                    qx, qy, qz = opx + t * dpx, opy + t * dpy, opz + t * dpz
                    if math.sqrt(qx * qx + qy * qy + qz * qz) <= r + EDGE_TOLERANCE_M:
                        best = t
        return best
    lo_ = (prm[6] * px + prm[7] * py + prm[8] * pz, prm[9] * px + prm[10] * py + prm[11] * pz,
           prm[12] * px + prm[13] * py + prm[14] * pz)
    ld = (prm[6] * dx + prm[7] * dy + prm[8] * dz, prm[9] * dx + prm[10] * dy + prm[11] * dz,
          prm[12] * dx + prm[13] * dy + prm[14] * dz)
    t_near, t_far = -math.inf, math.inf
    for i in range(3):
        h = prm[3 + i]
        if abs(ld[i]) < 1e-18:
            if abs(lo_[i]) > h:
                return math.inf
        else:
            t1 = (-h - lo_[i]) / ld[i]
            t2 = (h - lo_[i]) / ld[i]
            t_near = max(t_near, min(t1, t2))
            t_far = min(t_far, max(t1, t2))
    if t_far >= t_near - EDGE_TOLERANCE_M and t_far >= 0.0:
        return max(t_near, 0.0)
    return best


@njit(cache=True, inline="always")
def sdf_first(kinds, params, count, px, py, pz):
    """Signed distance of one point to the union of the first ``count`` primitives (inf if
    none): the one-point form that kernels flying many scenes at once call per scene."""
    best = math.inf
    for k in range(count):
        best = min(best, _sdf_one(kinds[k], params[k], px, py, pz))
    return best


@njit(cache=True, inline="always")
def _sdf_union(points, i, kinds, params):
    return sdf_first(kinds, params, kinds.shape[0], points[i, 0], points[i, 1], points[i, 2])


@njit(cache=True)
def sdf_serial(points, kinds, params):
    """Signed distance of each point to the union of primitives: float64[N] (inf if none)."""
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = _sdf_union(points, i, kinds, params)
    return out


@njit(cache=True, parallel=True)
def sdf_parallel(points, kinds, params):
    """``sdf_serial`` over numba's threads."""
    out = np.empty(points.shape[0])
    for i in prange(points.shape[0]):
        out[i] = _sdf_union(points, i, kinds, params)
    return out


def sdf(points, kinds, params):
    """``sdf_serial`` or ``sdf_parallel`` by :func:`pilot.threads.parallel`."""
    kernel = sdf_parallel if parallel(points.shape[0], SDF_PARALLEL_MIN) else sdf_serial
    return kernel(points, kinds, params)


@njit(cache=True, inline="always")
def _misses_sphere(ox, oy, oz, dx, dy, dz, cx, cy, cz, radius, max_range):
    """True when the unit ray surely misses the sphere within ``max_range``."""
    vx, vy, vz = cx - ox, cy - oy, cz - oz
    tca = vx * dx + vy * dy + vz * dz
    dist2 = vx * vx + vy * vy + vz * vz
    if dist2 <= radius * radius:
        return False
    if tca < 0.0 or tca - radius > max_range:
        return True
    return dist2 - tca * tca > radius * radius


@njit(cache=True)
def bounding_spheres(lo, hi):
    """Centre float64[N, 3] and radius float64[N] of each primitive's bounding-box sphere."""
    centre = (lo + hi) * 0.5
    radius = np.empty(lo.shape[0])
    for k in range(lo.shape[0]):
        radius[k] = 0.5 * math.sqrt(((hi[k] - lo[k]) ** 2).sum())
    return centre, radius


@njit(cache=True, inline="always")
def hit_first(kinds, params, centre, radius, count, max_range, ox, oy, oz, dx, dy, dz):
    """First hit distance of one unit ray within ``max_range`` among the first ``count``
    primitives (``centre``, ``radius``: their bounding spheres); inf: none."""
    best = math.inf
    for k in range(count):
        if _misses_sphere(ox, oy, oz, dx, dy, dz, centre[k, 0], centre[k, 1], centre[k, 2],
                          radius[k], max_range):
            continue
        best = min(best, _ray_one(kinds[k], params[k], ox, oy, oz, dx, dy, dz))
    return best if best <= max_range else math.inf


@njit(cache=True, inline="always")
def _first_hit(origins, directions, i, max_range, kinds, params, centre, radius):
    return hit_first(kinds, params, centre, radius, kinds.shape[0], max_range, origins[i, 0],
                     origins[i, 1], origins[i, 2], directions[i, 0], directions[i, 1],
                     directions[i, 2])


@njit(cache=True)
def raycast_serial(origins, directions, max_range, kinds, params, lo, hi):
    """First hit distance of each unit ray within ``max_range``: float64[N] (inf: none)."""
    centre, radius = bounding_spheres(lo, hi)
    out = np.empty(origins.shape[0])
    for i in range(origins.shape[0]):
        out[i] = _first_hit(origins, directions, i, max_range, kinds, params, centre, radius)
    return out


@njit(cache=True, parallel=True)
def raycast_parallel(origins, directions, max_range, kinds, params, lo, hi):
    """``raycast_serial`` over numba's threads."""
    centre, radius = bounding_spheres(lo, hi)
    out = np.empty(origins.shape[0])
    for i in prange(origins.shape[0]):
        out[i] = _first_hit(origins, directions, i, max_range, kinds, params, centre, radius)
    return out


def raycast(origins, directions, max_range, kinds, params, lo, hi):
    """``raycast_serial`` or ``raycast_parallel`` by :func:`pilot.threads.parallel`."""
    kernel = raycast_parallel if parallel(origins.shape[0], RAYS_PARALLEL_MIN) else \
        raycast_serial
    return kernel(origins, directions, max_range, kinds, params, lo, hi)


@njit(cache=True)
def screen_rects(origin, rotation_wo, lo, hi, fx, fy, cx, cy, width, height, max_range):
    """Conservative pixel rectangle of each primitive's bounding box: int64[N, 4] rows
    (v0, v1, u0, u1), inclusive; v0 = -1 marks a primitive culled (behind the camera, off
    the image, or farther than ``max_range`` in z-depth). A box that crosses the camera
    plane gets the whole image."""
    n = lo.shape[0]
    rects = np.full((n, 4), -1, dtype=np.int64)
    for k in range(n):
        u_min, u_max, v_min, v_max = math.inf, -math.inf, math.inf, -math.inf
        z_min, z_max, crosses = math.inf, -math.inf, False
        for corner in range(8):
            wx = (hi[k, 0] if corner & 1 else lo[k, 0]) - origin[0]
            wy = (hi[k, 1] if corner & 2 else lo[k, 1]) - origin[1]
            wz = (hi[k, 2] if corner & 4 else lo[k, 2]) - origin[2]
            xc = rotation_wo[0, 0] * wx + rotation_wo[1, 0] * wy + rotation_wo[2, 0] * wz
            yc = rotation_wo[0, 1] * wx + rotation_wo[1, 1] * wy + rotation_wo[2, 1] * wz
            zc = rotation_wo[0, 2] * wx + rotation_wo[1, 2] * wy + rotation_wo[2, 2] * wz
            z_min, z_max = min(z_min, zc), max(z_max, zc)
            if zc < 1e-6:
                crosses = True
                continue
            u, v = fx * xc / zc + cx, fy * yc / zc + cy
            u_min, u_max = min(u_min, u), max(u_max, u)
            v_min, v_max = min(v_min, v), max(v_max, v)
        if z_max <= 0.0 or z_min > max_range:  # behind the camera, or all beyond its range
            continue
        if crosses:
            rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3] = 0, height - 1, 0, width - 1
            continue
        v0, v1 = max(math.floor(v_min), 0), min(math.ceil(v_max), height - 1)
        u0, u1 = max(math.floor(u_min), 0), min(math.ceil(u_max), width - 1)
        if v0 > v1 or u0 > u1:
            continue
        rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3] = v0, v1, u0, u1
    return rects


@njit(cache=True, inline="always")
def _render_row(out, v, origin, r, directions_o, z_per_distance, kinds, params, rects,
                min_range, max_range):
    width = directions_o.shape[1]
    row = np.full(width, math.inf)
    ox, oy, oz = origin[0], origin[1], origin[2]
    for k in range(kinds.shape[0]):
        if rects[k, 0] < 0 or v < rects[k, 0] or v > rects[k, 1]:
            continue
        for u in range(rects[k, 2], rects[k, 3] + 1):
            a, b, c = directions_o[v, u, 0], directions_o[v, u, 1], directions_o[v, u, 2]
            dx = r[0, 0] * a + r[0, 1] * b + r[0, 2] * c
            dy = r[1, 0] * a + r[1, 1] * b + r[1, 2] * c
            dz = r[2, 0] * a + r[2, 1] * b + r[2, 2] * c
            row[u] = min(row[u], _ray_one(kinds[k], params[k], ox, oy, oz, dx, dy, dz))
    for u in range(width):
        z = row[u] * z_per_distance[v, u]
        out[v, u] = max_range if z >= max_range else (0.0 if z < min_range else z)


@njit(cache=True)
def render_depth_serial(origin, rotation_wo, directions_o, z_per_distance, kinds, params, lo,
                        hi, fx, fy, cx, cy, min_range, max_range):
    """Z-depth image of a pinhole camera: float32[H, W] metres, ``max_range`` where no
    surface lies within range and 0 where the surface is closer than ``min_range``.

    ``directions_o: float64[H, W, 3]`` are the unit pixel rays in the optical frame and
    ``z_per_distance: float64[H, W]`` their optical-axis components; ``rotation_wo`` maps
    optical to world. Each primitive is tested only on the pixels of its screen rectangle,
    so the cost scales with the image area the obstacles cover.
    """
    height, width = directions_o.shape[0], directions_o.shape[1]
    rects = screen_rects(origin, rotation_wo, lo, hi, fx, fy, cx, cy, width, height,
                         max_range)
    out = np.empty((height, width), dtype=np.float32)
    for v in range(height):
        _render_row(out, v, origin, rotation_wo, directions_o, z_per_distance, kinds, params,
                    rects, min_range, max_range)
    return out


@njit(cache=True, parallel=True)
def render_depth_parallel(origin, rotation_wo, directions_o, z_per_distance, kinds, params,
                          lo, hi, fx, fy, cx, cy, min_range, max_range):
    """``render_depth_serial`` with its rows over numba's threads."""
    height, width = directions_o.shape[0], directions_o.shape[1]
    rects = screen_rects(origin, rotation_wo, lo, hi, fx, fy, cx, cy, width, height,
                         max_range)
    out = np.empty((height, width), dtype=np.float32)
    for v in prange(height):
        _render_row(out, v, origin, rotation_wo, directions_o, z_per_distance, kinds, params,
                    rects, min_range, max_range)
    return out


def render_depth(origin, rotation_wo, directions_o, *args):
    """``render_depth_serial`` or ``render_depth_parallel`` by :func:`pilot.threads.parallel`
    (the crossover counts pixels)."""
    pixels = directions_o.shape[0] * directions_o.shape[1]
    kernel = render_depth_parallel if parallel(pixels, RENDER_PARALLEL_MIN) else \
        render_depth_serial
    return kernel(origin, rotation_wo, directions_o, *args)
