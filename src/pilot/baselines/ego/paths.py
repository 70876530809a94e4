"""The ego planner's paths in time: quintic boundary-value pieces (upstream's
``PolynomialTraj::one_segment_traj_gen``), the straight global reference, and the two
initial paths of a replan (``planner_manager.cpp:reboundReplan``).

Positions in metres (world), times in seconds from the path's start.
"""

from __future__ import annotations

import math

import numpy as np

from pilot.baselines.ego import bspline


def quintic(p0, v0, a0, p1, v1, a1, duration_s: float) -> np.ndarray:
    """Coefficients float[6, 3] (p(τ) = Σ c_k τ^k) of the quintic from (p0, v0, a0) to
    (p1, v1, a1) in ``duration_s``."""
    t = duration_s
    m = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, t, t**2, t**3, t**4, t**5], [0, 1, 2 * t, 3 * t**2, 4 * t**3, 5 * t**4],
                  [0, 0, 2, 6 * t, 12 * t**2, 20 * t**3]])
    return np.linalg.solve(m, np.array([p0, v0, a0, p1, v1, a1], dtype=float))


def polynomial_at(coefficients: np.ndarray, t: float, order: int = 0) -> np.ndarray:
    k = np.arange(6)
    if order == 0:
        weights = t**k
    elif order == 1:
        weights = np.where(k >= 1, k * t ** np.maximum(k - 1, 0), 0.0)
    else:
        weights = np.where(k >= 2, k * (k - 1) * t ** np.maximum(k - 2, 0), 0.0)
    return weights @ coefficients


class Pieces:
    """A piecewise quintic in time: [(duration s, coefficients float[6, 3])], each piece's
    time starting at 0."""

    def __init__(self, pieces: list[tuple[float, np.ndarray]]) -> None:
        self.pieces, self.duration = pieces, sum(d for d, _ in pieces)

    def at(self, t: float, order: int = 0) -> np.ndarray:
        for duration, c in self.pieces[:-1]:
            if t <= duration:
                return polynomial_at(c, t, order)
            t -= duration
        return polynomial_at(self.pieces[-1][1], t, order)


class GlobalReference:
    """A straight line start → goal flown on a trapezoidal speed profile (v_max, a_max)."""

    def __init__(self, start: np.ndarray, goal: np.ndarray, max_vel: float,
                 max_acc: float) -> None:
        self.start, self.goal = start.copy(), goal.copy()
        self.length = float(np.linalg.norm(goal - start))
        self.direction = (goal - start) / self.length if self.length > 0 else np.zeros(3)
        ramp = max_vel**2 / max_acc
        self.peak = max_vel if self.length > ramp else math.sqrt(self.length * max_acc)
        self.t_ramp = self.peak / max_acc
        self.acc = max_acc
        cruise_m = max(self.length - self.peak * self.t_ramp, 0.0)
        self.duration = 2 * self.t_ramp + cruise_m / self.peak if self.length > 0 else 0.0

    def _s(self, t: float) -> tuple[float, float]:
        t = min(max(t, 0.0), self.duration)
        if t < self.t_ramp:
            return 0.5 * self.acc * t * t, self.acc * t
        if t > self.duration - self.t_ramp:
            r = self.duration - t
            return self.length - 0.5 * self.acc * r * r, self.acc * r
        return 0.5 * self.acc * self.t_ramp**2 + self.peak * (t - self.t_ramp), self.peak

    def position(self, t: float) -> np.ndarray:
        return self.start + self._s(t)[0] * self.direction

    def velocity(self, t: float) -> np.ndarray:
        return self._s(t)[1] * self.direction


def polynomial_samples(p0, v0, a0, target, target_vel, max_vel: float, max_acc: float,
                       spacing_m: float, ts: float, rng: np.random.Generator | None = None,
                       failures: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """Upstream's polynomial init: a quintic from the start state (p0, v0, a0) to the target
    (or, given ``rng``, two through a random midpoint, spread less after ``failures``
    consecutive failures), sampled every ``ts`` (÷ 1.5 until no step exceeds 1.5 ×
    ``spacing_m`` and there are ≥ 7 samples). Returns (samples float[K, 3], end derivatives
    float[4, 3] = (v0, v_target, a0, a_end), ts)."""
    distance = float(np.linalg.norm(target - p0))
    ramp = max_vel**2 / max_acc
    duration = math.sqrt(distance / max_acc) if ramp > distance else \
        (distance - ramp) / max_vel + 2 * max_vel / max_acc
    if rng is None:
        path = Pieces([(duration, quintic(p0, v0, a0, target, target_vel, np.zeros(3),
                                          duration))])
    else:
        d = p0 - target
        horizontal = np.cross(d, [0.0, 0.0, 1.0])
        horizontal /= max(np.linalg.norm(horizontal), 1e-9)
        vertical = np.cross(d, horizontal)
        vertical /= max(np.linalg.norm(vertical), 1e-9)
        shrink = -0.978 / (failures + 0.989) + 0.989
        u = rng.random(2)
        middle = (p0 + target) / 2 + (u[0] - 0.5) * distance * horizontal * 0.8 * shrink \
            + (u[1] - 0.5) * distance * vertical * 0.4 * shrink
        # a two-piece quintic through the midpoint (at the mean velocity, no acceleration)
        # stands in for upstream's two-segment min-snap: it is only an initial guess
        v_mid = (target - p0) / duration
        half = duration / 2
        path = Pieces([(half, quintic(p0, v0, a0, middle, v_mid, np.zeros(3), half)),
                       (half, quintic(middle, v_mid, np.zeros(3), target, target_vel,
                                      np.zeros(3), half))])
    ts *= 1.5
    while True:
        ts /= 1.5
        samples, last, too_far = [], path.at(0.0), False
        t = 0.0
        while t < duration:
            point = path.at(t)
            if np.linalg.norm(last - point) > spacing_m * 1.5:
                too_far = True
                break
            last = point
            samples.append(point)
            t += ts
        if not too_far and len(samples) >= 7:
            break
    t -= ts
    derivatives = np.array([path.at(0.0, 1), target_vel, path.at(0.0, 2), path.at(t, 2)])
    return np.array(samples), derivatives, ts


def previous_samples(points: np.ndarray, dt: float, t_cur: float, target, target_vel,
                     max_vel: float, spacing_m: float, ts: float
                     ) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
    """Upstream's previous-trajectory init: the executing spline (``points``, ``dt``) from
    ``t_cur`` sampled every ``ts``, extended by a quintic to the target, resampled every
    ``spacing_m`` of arc length (÷ 1.5 until ≥ 7 samples), the target appended. Returns
    (samples, end derivatives) or (None, None) when nothing of the spline is left."""
    total = bspline.duration(points, dt)
    times = np.arange(t_cur, total + 1e-3, ts)
    if not len(times):
        return None, None
    at = lambda t, order=0: bspline.evaluate(points, dt, np.array([t]), order)[0]  # noqa: E731
    path = list(bspline.evaluate(points, dt, times))
    t = float(times[-1])
    end = at(t)
    poly_time = float(np.linalg.norm(end - target)) / max_vel * 2
    if poly_time > ts:
        c = quintic(end, at(t, 1), at(t, 2), target, target_vel, np.zeros(3), poly_time)
        path += [polynomial_at(c, tau) for tau in np.arange(ts, poly_time, ts)]
    path = np.array(path)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    spacing = spacing_m * 1.5
    while True:
        spacing /= 1.5
        samples, length, i = [], 0.0, 0
        while i <= len(arc) - 2 and length <= arc[-1]:
            if arc[i] <= length < arc[i + 1]:
                w = (length - arc[i]) / (arc[i + 1] - arc[i])
                samples.append(w * path[i + 1] + (1 - w) * path[i])
                length += spacing
            else:
                i += 1
        samples.append(target)
        if len(samples) >= 7:
            break
    return np.array(samples), np.array([at(t_cur, 1), target_vel, at(t_cur, 2), np.zeros(3)])
