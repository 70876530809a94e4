"""The expert's upper-level guide: a shortest path on a grid of the privileged map.

The paper's §III-A lets the local planner follow an upper-level planner where route-level
decisions are needed (the Narrow Gap walls). The expert plans, once per trial, a
clearance-weighted shortest path (Dijkstra on a 26-connected 3-D grid, 8-connected in 2-D)
from start to goal over the cells whose exact SDF is at least ``clearance``; during flight
the point ``lookahead`` metres ahead of the vehicle's progress along it becomes the goal of
J_g. Where no path exists, the guide is the straight segment to the goal.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from pilot.world import Arena


def grid_path(arena: Arena, start: np.ndarray, goal: np.ndarray, dim: int, resolution: float,
              clearance: float, preferred: float, plane_z: float | None = None,
              forward_only: bool = False, margin: float = 0.0) -> np.ndarray:
    """Waypoints float[P, dim] from ``start`` to ``goal`` (world, m), both included.

    Args:
        dim: 3 (grid over the bounds) or 2 (the horizontal plane at ``plane_z``).
        forward_only: every step advances in +x (a path an aircraft that cannot stop or
            turn on the spot can follow: headings within ±45° of +x, the start → goal axis).
        margin: the grid keeps this far inside the bounds.
    """
    lo, hi = arena.bounds.lo[:dim] + margin, arena.bounds.hi[:dim] - margin
    axes = [np.arange(a, b + 1e-9, resolution) for a, b in zip(lo, hi, strict=True)]
    shape = tuple(len(a) for a in axes)
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    points = centres if dim == 3 else np.column_stack([centres, np.full(len(centres),
                                                                         plane_z)])
    sdf = arena.sdf(points) if arena.obstacles else np.full(len(points), np.inf)
    ids = np.arange(len(centres)).reshape(shape)

    def nearest(p: np.ndarray) -> int:
        index = np.clip(np.round((p[:dim] - lo) / resolution).astype(int), 0,
                        np.array(shape) - 1)
        return int(ids[tuple(index)])

    s, g = nearest(start), nearest(goal)
    free = sdf >= clearance
    free[[s, g]] = True
    cost = 1.0 + 2.0 * np.clip(1.0 - sdf / preferred, 0.0, 1.0)  # per cell, ≥ 1
    rows, cols, weights = [], [], []
    for offset in itertools.product((-1, 0, 1), repeat=dim):
        if offset <= (0,) * dim:  # each undirected edge once
            continue
        if forward_only and offset[0] != 1:
            continue
        src = tuple(slice(max(0, -o), n - max(0, o)) for o, n in zip(offset, shape,
                                                                      strict=True))
        dst = tuple(slice(max(0, o), n - max(0, -o) if o < 0 else n) for o, n in
                    zip(offset, shape, strict=True))
        a, b = ids[src].ravel(), ids[dst].ravel()
        keep = free[a] & free[b]
        a, b = a[keep], b[keep]
        rows.append(a)
        cols.append(b)
        weights.append(resolution * np.linalg.norm(offset) * 0.5 * (cost[a] + cost[b]))
    n = len(centres)
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    _, predecessors = dijkstra(graph, directed=forward_only, indices=s,
                               return_predecessors=True)
    if predecessors[g] < 0 and g != s:
        return np.stack([start[:dim], goal[:dim]])
    chain = [g]
    while chain[-1] != s:
        chain.append(int(predecessors[chain[-1]]))
    path = centres[chain[::-1]]
    return np.vstack([start[:dim], path[1:-1], goal[:dim]])


class GuideFollower:
    """Tracks progress along a polyline and gives the local goal ``lookahead`` ahead.

    With ``clearance`` (float[P], the SDF at each waypoint) the lookahead shrinks in
    proportion to the smallest clearance within it below ``preferred`` (to at least
    ``min_fraction``): the goal pull, hence the speed, drops through narrow passages.
    """

    def __init__(self, waypoints: np.ndarray, lookahead: float,
                 clearance: np.ndarray | None = None, preferred: float = 1.0,
                 min_fraction: float = 0.4) -> None:
        self.points = np.asarray(waypoints, dtype=float)
        steps = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.arc = np.concatenate([[0.0], np.cumsum(steps)])
        self.lookahead = float(lookahead)
        self.clearance = None if clearance is None else np.asarray(clearance, dtype=float)
        self.preferred, self.min_fraction = float(preferred), float(min_fraction)
        self.progress = 0.0

    def local_goal(self, position: np.ndarray, window: float = 5.0) -> np.ndarray:
        """Project ``position`` on the path (never moving back, at most ``window`` m ahead of
        the last progress) and return the point ``lookahead`` further along."""
        a, b = self.points[:-1], self.points[1:]
        seg = b - a
        length2 = np.maximum((seg**2).sum(axis=1), 1e-12)
        u = np.clip(((position - a) * seg).sum(axis=1) / length2, 0.0, 1.0)
        foot = a + u[:, None] * seg
        along = self.arc[:-1] + u * np.sqrt(length2)
        candidate = (along >= self.progress - 1e-9) & (along <= self.progress + window)
        if candidate.any():
            distance = np.where(candidate, np.linalg.norm(foot - position, axis=1), np.inf)
            self.progress = max(self.progress, float(along[np.argmin(distance)]))
        return self.point_at(self.progress + self.current_lookahead())

    def current_lookahead(self) -> float:
        if self.clearance is None:
            return self.lookahead
        ahead = (self.arc >= self.progress) & (self.arc <= self.progress + self.lookahead)
        tightest = self.clearance[ahead].min() if ahead.any() else self.preferred
        fraction = np.clip(tightest / self.preferred, self.min_fraction, 1.0)
        return self.lookahead * float(fraction)

    def ahead(self, distances: np.ndarray) -> np.ndarray:
        """Points float[T, dim] at ``distances`` (m) beyond the current progress."""
        return np.array([self.point_at(self.progress + d) for d in distances])

    def point_at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.arc[-1])
        i = min(int(np.searchsorted(self.arc, s, side="right")) - 1, len(self.points) - 2)
        span = self.arc[i + 1] - self.arc[i]
        t = 0.0 if span <= 0 else (s - self.arc[i]) / span
        return self.points[i] + t * (self.points[i + 1] - self.points[i])
