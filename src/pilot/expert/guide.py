"""The expert's upper-level guide: a path on the privileged map.

The paper's §III-A lets the local planner follow an upper-level planner where route-level
decisions are needed (the Narrow Gap walls). The expert plans, once per trial, either

- :func:`grid_path`: a clearance-weighted shortest path (Dijkstra on a 26-connected 3-D
  grid, 8-connected in 2-D) from start to goal over the cells whose exact SDF is at least
  ``clearance`` (the quadrotor); where no path exists, the straight segment to the goal; or
- :func:`curvature_bounded_path`: a hybrid-A* path of bounded curvature in the plane at the
  fixed-wing's altitude, along which the aircraft's own L1 flight keeps its clearance (the
  fixed-wing: a grid path's corners are not flyable at ≥ 8 m/s and ≤ 16 m/s², and L1
  guidance, aiming 1 s ahead, cuts inside every change of curvature by up to ~2 m).

During flight the point ``lookahead`` metres ahead of the vehicle's progress along it
(:class:`GuideFollower`) becomes the goal of J_g, or the points at a speed × t_i ahead.
World frame, metres, radians.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from pilot.world import Arena


def grid_path(arena: Arena, start: np.ndarray, goal: np.ndarray, dim: int, resolution: float,
              clearance: float, preferred: float, plane_z: float | None = None,
              forward_only: bool = False, margin: float = 0.0,
              narrower: tuple[float, ...] = ()) -> np.ndarray:
    """Waypoints float[P, dim] from ``start`` to ``goal`` (world, m), both included; the
    straight segment when no path keeps ``clearance`` nor any of the ``narrower``
    clearances, tried in turn (an opening narrower than twice the first).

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
    cost = 1.0 + 2.0 * np.clip(1.0 - sdf / preferred, 0.0, 1.0)  # per cell, ≥ 1

    def search(keep_m: float) -> np.ndarray | None:
        free = sdf >= keep_m
        free[[s, g]] = True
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
        graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows),
                                                      np.concatenate(cols))),
                           shape=(n, n)).tocsr()
        _, predecessors = dijkstra(graph, directed=forward_only, indices=s,
                                   return_predecessors=True)
        if predecessors[g] < 0 and g != s:
            return None
        chain = [g]
        while chain[-1] != s:
            chain.append(int(predecessors[chain[-1]]))
        path = centres[chain[::-1]]
        return np.vstack([start[:dim], path[1:-1], goal[:dim]])

    for keep_m in (clearance, *narrower):
        path = search(keep_m)
        if path is not None:
            return path
    return np.stack([start[:dim], goal[:dim]])


class GuideFollower:
    """Tracks progress along a polyline and gives the local goal ``lookahead`` ahead.

    With ``clearance`` (float[P], the SDF at each waypoint) the lookahead shrinks in
    proportion to the smallest clearance within it below ``preferred`` (to at least
    ``min_fraction``): the goal pull, hence the speed, drops through narrow passages.
    With ``extend``, points beyond the end continue along the last segment (an aircraft that
    cannot stop flies on through the goal; without it they stop at the goal).
    """

    def __init__(self, waypoints: np.ndarray, lookahead: float,
                 clearance: np.ndarray | None = None, preferred: float = 1.0,
                 min_fraction: float = 0.4, extend: bool = False) -> None:
        self.extend = bool(extend)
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
        s = max(s, 0.0) if self.extend else min(max(s, 0.0), self.arc[-1])
        i = min(int(np.searchsorted(self.arc, s, side="right")) - 1, len(self.points) - 2)
        span = self.arc[i + 1] - self.arc[i]
        t = 0.0 if span <= 0 else (s - self.arc[i]) / span
        return self.points[i] + t * (self.points[i + 1] - self.points[i])


class ClearanceMap:
    """The exact SDF of an arena's horizontal slice, sampled on a grid and read bilinearly.

    Args:
        arena: the privileged arena.
        plane_z: the slice's altitude (world z, m).
        resolution: grid spacing (m).
        margin: points closer than this to the bounds (x, y) read ``-inf``.
    """

    def __init__(self, arena: Arena, plane_z: float, resolution: float,
                 margin: float = 0.0) -> None:
        self.lo = arena.bounds.lo[:2].astype(float)
        self.hi = arena.bounds.hi[:2].astype(float)
        self.resolution, self.margin = float(resolution), float(margin)
        self.axes = [np.arange(a, b + 1e-9, resolution) for a, b in zip(self.lo, self.hi,
                                                                          strict=True)]
        xs, ys = np.meshgrid(*self.axes, indexing="ij")
        points = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, plane_z)])
        sdf = arena.sdf(points) if arena.obstacles else np.full(len(points), 1e3)
        self.values = np.minimum(sdf, 1e3).reshape(xs.shape)  # float[X, Y], m

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Clearance (m) at float[..., 2] world points; ``-inf`` outside bounds − margin."""
        xy = np.asarray(xy, dtype=float)
        u = (xy - self.lo) / self.resolution
        shape = np.array(self.values.shape)
        i = np.clip(np.floor(u).astype(int), 0, shape - 2)
        f = np.clip(u - i, 0.0, 1.0)
        v = self.values
        i0, i1 = i[..., 0], i[..., 1]
        fx, fy = f[..., 0], f[..., 1]
        out = ((1 - fx) * (1 - fy) * v[i0, i1] + fx * (1 - fy) * v[i0 + 1, i1]
               + (1 - fx) * fy * v[i0, i1 + 1] + fx * fy * v[i0 + 1, i1 + 1])
        inside = np.all((xy >= self.lo + self.margin) & (xy <= self.hi - self.margin), axis=-1)
        return np.where(inside, out, -np.inf)

    def distance_to(self, goal: np.ndarray, clearance: float) -> np.ndarray:
        """float[X, Y]: the 8-connected grid distance (m) from each cell to ``goal`` through
        cells with at least ``clearance`` (``inf``: no such way): a heuristic for A*."""
        shape = self.values.shape
        xs, ys = np.meshgrid(*self.axes, indexing="ij")
        free = (self(np.stack([xs, ys], -1)) >= clearance).ravel()
        ids = np.arange(free.size).reshape(shape)
        rows, cols, weights = [], [], []
        for offset in ((1, 0), (0, 1), (1, 1), (1, -1)):
            src = tuple(slice(max(0, -o), n - max(0, o)) for o, n in zip(offset, shape,
                                                                          strict=True))
            dst = tuple(slice(max(0, o), n + min(0, o)) for o, n in zip(offset, shape,
                                                                         strict=True))
            a, b = ids[src].ravel(), ids[dst].ravel()
            keep = free[a] & free[b]
            rows.append(a[keep])
            cols.append(b[keep])
            weights.append(np.full(keep.sum(), self.resolution * np.hypot(*offset)))
        graph = coo_matrix((np.concatenate(weights),
                            (np.concatenate(rows), np.concatenate(cols))),
                           shape=(free.size, free.size)).tocsr()
        g = np.clip(np.round((goal[:2] - self.lo) / self.resolution).astype(int), 0,
                    np.array(shape) - 1)
        return dijkstra(graph, directed=False, indices=int(ids[tuple(g)])).reshape(shape)


def curvature_bounded_path(clearance_map: ClearanceMap, start: np.ndarray, heading: float,
                           goal: np.ndarray, *, turn_radius: float, min_clearance: float,
                           preferred: float, pursuit_speed: float | None = None,
                           flight_clearance: float = 0.0, lookahead_s: float = 1.0,
                           max_lateral_acceleration: float = 16.0, step: float = 2.0,
                           sample: float = 0.5, heading_bins: int = 72, cell: float = 1.0,
                           goal_tolerance: float = 2.0, clearance_weight: float = 2.0,
                           greed: float = 1.0, max_expansions: int = 30_000
                           ) -> np.ndarray | None:
    """A hybrid-A* path an aircraft with a turn radius ≥ ``turn_radius`` can fly, or None.

    The search (Dolgov et al. 2008, forward arcs only) grows continuous states (x, y, ψ) by
    arcs of length ``step`` with curvature in {0, ±1/(2R), ±1/R}, R = ``turn_radius``; a
    state is pruned when another reached the same (``cell`` m, 360/``heading_bins`` °) bin
    first. Every sample of every arc keeps ``min_clearance`` (m) from the obstacles and stays
    inside the map's margin. The heuristic is ``greed`` × the grid distance to the goal
    (admissible with ``greed`` = 1: every arc costs at least its length; above 1 the search
    is faster and the path up to ``greed`` × costlier than the best).

    With ``pursuit_speed`` (m/s), each state also carries the aircraft that flies the path
    by L1 guidance (:func:`pursuit_flight`): it aims ``pursuit_speed × lookahead_s`` ahead on
    the path, i.e. at the samples of the newest arc, and so cuts inside every change of
    curvature; its flight must keep ``flight_clearance`` (m) too. It starts that far behind
    the start on the initial heading, so it passes the start as the path's end reaches
    ``pursuit_speed × lookahead_s`` beyond it. An arc costs its length × (1 + w (1 −
    c/preferred)²), c the clearance (of path and flight) along it clipped at ``preferred``:
    the path keeps away from obstacles where it can and squeezes through gaps where it must.

    Args:
        start: float[2] world start (m); heading: its heading ψ (rad, from +x).
        goal: float[2]; the search ends at the first sample within ``goal_tolerance`` (m).

    Returns:
        float[P, 2] points every ``sample`` m (start first, the goal last), or None when no
        such path was found within ``max_expansions`` arc expansions.
    """
    import heapq

    start, goal = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    kappa = np.array([0.0, 0.5, -0.5, 1.0, -1.0]) / turn_radius
    s = np.arange(sample, step + 1e-9, sample)  # arc lengths of the samples
    with np.errstate(divide="ignore", invalid="ignore"):
        local_x = np.where(kappa[:, None] == 0, s, np.sin(kappa[:, None] * s) / kappa[:, None])
        local_y = np.where(kappa[:, None] == 0, 0.0,
                           (1 - np.cos(kappa[:, None] * s)) / kappa[:, None])
    turn = kappa * step  # heading change of each arc (rad)
    distance = clearance_map.distance_to(goal, min_clearance)
    res, lo = clearance_map.resolution, clearance_map.lo
    top = np.array(distance.shape) - 1
    lookahead = 0.0 if pursuit_speed is None else pursuit_speed * lookahead_s

    def heuristic(p: np.ndarray) -> float:
        i = np.clip(np.round((p - lo) / res).astype(int), 0, top)
        return greed * (float(distance[i[0], i[1]]) - res)

    def key(p: np.ndarray, psi: float) -> tuple[int, int, int]:
        b = int(np.round(psi / (2 * np.pi) * heading_bins)) % heading_bins
        return int(np.floor(p[0] / cell)), int(np.floor(p[1] / cell)), b

    def fly(aircraft: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """The aircraft float[A, 3] (x, y, ψ) after one ``sample`` of flight toward each of
        the targets float[A, S, 2] in turn: float[A, S, 3]."""
        out = np.empty((*targets.shape[:2], 3))
        v, dt = pursuit_speed, sample / pursuit_speed
        x = np.repeat(aircraft[None], len(targets), 0) if aircraft.ndim == 1 else aircraft
        for k in range(targets.shape[1]):
            d = targets[:, k] - x[:, :2]
            eta = np.arctan2(d[:, 1], d[:, 0]) - x[:, 2]
            l1 = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-6)
            a = np.clip(2 * v**2 / l1 * np.sin(eta), -max_lateral_acceleration,
                        max_lateral_acceleration)
            psi = x[:, 2] + a / v * dt
            x = np.column_stack([x[:, 0] + v * dt * np.cos(psi), x[:, 1] + v * dt * np.sin(psi),
                                 psi])
            out[:, k] = x
        return out

    behind = start - lookahead * np.array([np.cos(heading), np.sin(heading)])
    # (xy, ψ, parent, arc samples, aircraft (x, y, ψ), path length)
    states = [(start, float(heading), -1, None, np.array([*behind, heading]), 0.0)]
    frontier = [(heuristic(start), 0.0, 0)]
    closed: set[tuple[int, int, int]] = set()
    expansions = 0
    while frontier and expansions < max_expansions:
        _, g, index = heapq.heappop(frontier)
        p, psi, _, _, aircraft, length = states[index]
        k = key(p, psi)
        if k in closed:
            continue
        closed.add(k)
        expansions += 1
        c, sn = np.cos(psi), np.sin(psi)
        xy = np.stack([p[0] + c * local_x - sn * local_y, p[1] + sn * local_x + c * local_y],
                      -1)  # [5 arcs, S samples, 2]
        clear = clearance_map(xy)
        ok = clear.min(axis=1) >= min_clearance
        if pursuit_speed is not None:
            flown = fly(aircraft, xy)  # [5, S, 3]
            flown_clear = clearance_map(flown[..., :2])
            if length + step <= lookahead:  # still behind the start: nothing to hit yet
                flown_clear[:] = np.inf
            ok &= flown_clear.min(axis=1) >= flight_clearance
            clear = np.minimum(clear, flown_clear)
        for a in np.flatnonzero(ok):
            near = np.linalg.norm(xy[a] - goal, axis=1) <= goal_tolerance
            if near.any():  # done: walk back the parents
                last = int(np.argmax(near))
                pieces = [xy[a, :last + 1], goal[None]]
                if pursuit_speed is not None:  # the aircraft still has to get there
                    tail = np.repeat(goal[None, None], int(lookahead / sample) + 1, 1)
                    if clearance_map(fly(flown[a, -1], tail)[0, :, :2]).min() < \
                            flight_clearance:
                        continue
                j = index
                while j > 0:
                    pieces.insert(0, states[j][3])
                    j = states[j][2]
                return np.vstack([start[None], *pieces])
            penalty = np.clip(1.0 - clear[a] / preferred, 0.0, 1.0) ** 2
            cost = g + step * (1.0 + clearance_weight * float(penalty.mean()))
            end, psi_end = xy[a, -1], float(np.remainder(psi + turn[a], 2 * np.pi))
            h = heuristic(end)
            if not np.isfinite(h) or key(end, psi_end) in closed:
                continue
            after = aircraft if pursuit_speed is None else flown[a, -1]
            states.append((end, psi_end, index, xy[a], after, length + step))
            heapq.heappush(frontier, (cost + h, cost, len(states) - 1))
    return None


def pursuit_flight(path: np.ndarray, heading: float, speed: float, lookahead_s: float = 1.0,
                   max_lateral_acceleration: float = 16.0, dt: float = 0.02) -> np.ndarray:
    """Where an aircraft flying L1 guidance along ``path`` goes: float[T, 2] (world, m).

    The fixed-wing tracks the plan's point ``lookahead_s`` ahead with L1 guidance
    (:mod:`pilot.vehicles.fixedwing`); a plan that follows ``path`` at ``speed`` (m/s) puts
    that point ``speed × lookahead_s`` ahead on it. L1 cuts the inside of every change of
    curvature, by up to ~2 m here, so the expert checks a guide's clearance along this
    flight, not along the path alone. Starts at ``path[0]`` with ``heading`` (rad); ends
    within 3 m of the path's end (or after 2 × its length at ``speed``).
    """
    from pilot.vehicles.fixedwing import l1_lateral_acceleration

    follower = GuideFollower(path, speed * lookahead_s)
    p, psi = np.asarray(path[0], float).copy(), float(heading)
    out = [p.copy()]
    for _ in range(int(2 * follower.arc[-1] / (speed * dt)) + 1):
        target = follower.local_goal(p)
        a = np.clip(l1_lateral_acceleration(p, psi, speed, target), -max_lateral_acceleration,
                    max_lateral_acceleration)
        psi += a / speed * dt
        p = p + speed * dt * np.array([np.cos(psi), np.sin(psi)])
        out.append(p.copy())
        if np.linalg.norm(p - path[-1]) <= 3.0:
            break
    return np.array(out)

