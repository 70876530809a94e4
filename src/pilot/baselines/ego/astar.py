"""EGO-Planner's A* (``dyn_a_star.cpp``) on the inflated voxel map, in numba.

A 26-connected grid of step ``step_m`` (EGO: 0.1 m) centred on the midpoint of start and
end, ``pool`` nodes a side (EGO: 100); g is the Euclidean step length in grid units, h the
3-D diagonal distance × (1 + 10⁻⁴). An occupied start (end) is pushed toward the end (start)
in steps until free. As upstream, a node already open that is reached more cheaply is
re-parented without being pushed again (its heap entry keeps the stale priority). Instead of
upstream's 0.2 s wall-clock limit the search stops after ``max_expansions`` expansions, so
that runs replay exactly on any machine.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pilot.mapping.voxel import query_one

TIE_BREAKER = 1.0 + 1e-4


class AStar:
    """Reusable A* workspace (its arrays are the pool; one search at a time).

    Args:
        pool: nodes per side of the search cube (EGO: 100).
        max_expansions: expansions before a search gives up.
    """

    def __init__(self, pool: int = 100, max_expansions: int = 200_000) -> None:
        self.pool, self.max_expansions = int(pool), int(max_expansions)
        size = self.pool**3
        self._g = np.zeros(size)
        self._parent = np.zeros(size, dtype=np.int64)
        self._stamp = np.zeros(size, dtype=np.int32)
        self._closed = np.zeros(size, dtype=np.int32)
        self._heap_f = np.zeros(size)
        self._heap_id = np.zeros(size, dtype=np.int64)
        self._path = np.zeros((self.pool**2, 3))
        self._search = 0
        self.last_expansions = 0

    def search(self, inflated: np.ndarray, lo: np.ndarray, resolution: float,
               start: np.ndarray, end: np.ndarray, step_m: float = 0.1) -> np.ndarray | None:
        """The path float[P, 3] (world, m) from start to end through free nodes, or None
        (out of the pool, no path, or the expansion cap)."""
        self._search += 1
        path = self._path
        n, expansions = _astar(inflated, lo, resolution, np.asarray(start, float),
                               np.asarray(end, float), step_m, self.pool, self.max_expansions,
                               self._search, self._g, self._parent, self._stamp, self._closed,
                               self._heap_f, self._heap_id, path)
        self.last_expansions = expansions
        return path[:n].copy() if n > 0 else None


@numba.njit(cache=True)
def _voxel_indices(lo, res, centre, step, half, pool, size, out):
    """Each pool node's voxel index along one axis (-1: outside the grid): the index
    ``query_one`` computes for the node's world coordinate, tabulated once per search."""
    for i in range(pool):
        v = math.floor(((i - half) * step + centre - lo) / res)
        out[i] = v if 0 <= v < size else -1


@numba.njit(cache=True)
def _heuristic(ax, ay, az, bx, by, bz):
    """EGO's diagonal heuristic × the tie breaker, grid units."""
    d0, d1, d2 = abs(ax - bx), abs(ay - by), abs(az - bz)
    if d0 > d1:
        d0, d1 = d1, d0
    if d1 > d2:
        d1, d2 = d2, d1
    if d0 > d1:
        d0, d1 = d1, d0
    return TIE_BREAKER * (math.sqrt(3.0) * d0 + math.sqrt(2.0) * (d1 - d0) + (d2 - d1))


@numba.njit(cache=True)
def _push(heap_f, heap_id, size, f, node):
    i = size
    heap_f[i], heap_id[i] = f, node
    while i > 0:
        parent = (i - 1) // 2
        if heap_f[parent] <= heap_f[i]:
            break
        heap_f[parent], heap_f[i] = heap_f[i], heap_f[parent]
        heap_id[parent], heap_id[i] = heap_id[i], heap_id[parent]
        i = parent
    return size + 1


@numba.njit(cache=True)
def _pop(heap_f, heap_id, size):
    node = heap_id[0]
    size -= 1
    heap_f[0], heap_id[0] = heap_f[size], heap_id[size]
    i = 0
    while True:
        left, right, best = 2 * i + 1, 2 * i + 2, i
        if left < size and heap_f[left] < heap_f[best]:
            best = left
        if right < size and heap_f[right] < heap_f[best]:
            best = right
        if best == i:
            break
        heap_f[best], heap_f[i] = heap_f[i], heap_f[best]
        heap_id[best], heap_id[i] = heap_id[i], heap_id[best]
        i = best
    return node, size


@numba.njit(cache=True)
def _astar(inflated, lo, res, start, end, step, pool, max_expansions, stamp, g, parent,
           seen, closed, heap_f, heap_id, path):
    centre = (start + end) / 2.0
    half = pool // 2
    s = start.copy()
    e = end.copy()
    # push an occupied start (end) along the line toward the other until free
    direction = end - start
    length = math.sqrt(direction[0] ** 2 + direction[1] ** 2 + direction[2] ** 2)
    if length > 0:
        direction = direction / length
    travelled = 0.0
    while query_one(inflated, lo, res, s[0], s[1], s[2]) == 1:
        s = s + step * direction
        travelled += step
        if travelled > length:
            return 0, 0
    travelled = 0.0
    while query_one(inflated, lo, res, e[0], e[1], e[2]) == 1:
        e = e - step * direction
        travelled += step
        if travelled > length:
            return 0, 0
    sx = math.floor((s[0] - centre[0]) / step + 0.5) + half
    sy = math.floor((s[1] - centre[1]) / step + 0.5) + half
    sz = math.floor((s[2] - centre[2]) / step + 0.5) + half
    ex = math.floor((e[0] - centre[0]) / step + 0.5) + half
    ey = math.floor((e[1] - centre[1]) / step + 0.5) + half
    ez = math.floor((e[2] - centre[2]) / step + 0.5) + half
    for c in (sx, sy, sz, ex, ey, ez):
        if c < 1 or c >= pool - 1:
            return 0, 0  # "ran out of pool"
    vx = np.empty(pool, dtype=np.int64)
    vy = np.empty(pool, dtype=np.int64)
    vz = np.empty(pool, dtype=np.int64)
    _voxel_indices(lo[0], res, centre[0], step, half, pool, inflated.shape[0], vx)
    _voxel_indices(lo[1], res, centre[1], step, half, pool, inflated.shape[1], vy)
    _voxel_indices(lo[2], res, centre[2], step, half, pool, inflated.shape[2], vz)
    start_id = (sx * pool + sy) * pool + sz
    end_id = (ex * pool + ey) * pool + ez
    seen[start_id] = stamp
    g[start_id] = 0.0
    parent[start_id] = -1
    size = _push(heap_f, heap_id, 0, _heuristic(sx, sy, sz, ex, ey, ez), start_id)
    expansions = 0
    while size > 0:
        node, size = _pop(heap_f, heap_id, size)
        if closed[node] == stamp:
            continue
        closed[node] = stamp
        if node == end_id:
            count = 0
            while node != -1 and count < path.shape[0]:
                nz_ = node % pool
                ny_ = (node // pool) % pool
                nx_ = node // (pool * pool)
                path[count, 0] = (nx_ - half) * step + centre[0]
                path[count, 1] = (ny_ - half) * step + centre[1]
                path[count, 2] = (nz_ - half) * step + centre[2]
                count += 1
                node = parent[node]
            if node != -1:
                return 0, expansions
            path[:count] = path[:count][::-1].copy()
            return count, expansions
        expansions += 1
        if expansions > max_expansions:
            return 0, expansions
        cz = node % pool
        cy = (node // pool) % pool
        cx = node // (pool * pool)
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                for dz in range(-1, 2):
                    if dx == 0 and dy == 0 and dz == 0:
                        continue
                    nx, ny, nz = cx + dx, cy + dy, cz + dz
                    if nx < 1 or ny < 1 or nz < 1 or nx >= pool - 1 or ny >= pool - 1 \
                            or nz >= pool - 1:
                        continue
                    nb = (nx * pool + ny) * pool + nz
                    if closed[nb] == stamp:
                        continue
                    if vx[nx] < 0 or vy[ny] < 0 or vz[nz] < 0 \
                            or inflated[vx[nx], vy[ny], vz[nz]] != 0:
                        continue
                    tentative = g[node] + math.sqrt(dx * dx + dy * dy + dz * dz)
                    if seen[nb] != stamp:
                        seen[nb] = stamp
                        g[nb] = tentative
                        parent[nb] = node
                        size = _push(heap_f, heap_id, size,
                                     tentative + _heuristic(nx, ny, nz, ex, ey, ez), nb)
                    elif tentative < g[nb]:  # re-parent, not re-pushed (as upstream)
                        g[nb] = tentative
                        parent[nb] = node
    return 0, expansions
