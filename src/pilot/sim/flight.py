"""The episode loop's physics in numba: the yaw rule, and one planning interval of the rigid
quadrotor flown, logged and judged in one call (:meth:`pilot.sim.episode.Episode.advance`;
the other vehicles step in Python, one call a physics step).

What a physics step does, in order (docs/design.md §4): the yaw reference turns toward the
plan's point ``lookahead_s`` ahead (:func:`yaw_rule`), the vehicle steps toward the sampled
reference (:func:`pilot.vehicles.rigid.rigid_step`), the sample is logged, and the judge
checks collision (exact SDF < radius), out of bounds, success and timeout, in that order.
"""

from __future__ import annotations

import math

from numba import njit

from pilot.vehicles.rigid import DT, rigid_step
from pilot.world.kernels import sdf_first

#: outcome codes of :func:`fly_rigid`, indexing :data:`OUTCOMES`
NONE, COLLISION, OUT_OF_BOUNDS, SUCCESS, TIMEOUT = range(5)
OUTCOMES = (None, "collision", "out_of_bounds", "success", "timeout")
TWO_PI = 2.0 * math.pi
#: the yaw rule holds the heading when the aim point is this close in xy (m)
YAW_HOLD_M = 0.3


@njit(cache=True, inline="always")
def _remainder(x, y):
    """IEEE remainder of x by y (``math.remainder``, which numba lacks), to rounding."""
    return x - y * round(x / y)


@njit(cache=True)
def yaw_rule(yaw_ref, dx, dy, max_step):
    """The next yaw reference (rad, in [−π, π]): toward the aim point (dx, dy) m away in xy
    by at most ``max_step`` rad, held when the point is within :data:`YAW_HOLD_M`."""
    if math.hypot(dx, dy) <= YAW_HOLD_M:
        return yaw_ref
    error = _remainder(math.atan2(dy, dx) - yaw_ref, TWO_PI)
    return _remainder(yaw_ref + min(max(error, -max_step), max_step), TWO_PI)


@njit(cache=True)
def fly_rigid(p, v, acc, rot, rate, yaw_ref, q, p_ref, v_ref, a_ref, p_ahead, external,
              yaw_step, kinds, params, lo, hi, goal, tolerance, radius, time_limit, step0,
              t, position, velocity, acceleration, acceleration_cmd, yaw, clearance, row0):
    """Fly the rigid quadrotor over the K sampled references float64[K, 3] (``p_ahead``:
    the yaw rule's aim points), logging each step at rows ``row0 + k`` of the log's arrays
    and judging it; stops at the first verdict. ``external`` float64[K, 3]: each step's
    external acceleration (m/s², world; the wind's drag, zeros in still air). ``yaw_ref``
    float64[1] and the state arrays
    are updated in place; ``step0`` is the physics step count before the interval.

    Returns (steps flown, outcome code: ``NONE`` if the interval ended without one)."""
    for k in range(p_ref.shape[0]):
        yaw_ref[0] = yaw_rule(yaw_ref[0], p_ahead[k, 0] - p[0], p_ahead[k, 1] - p[1],
                              yaw_step)
        rigid_step(p, v, acc, rot, rate, p_ref[k, 0], p_ref[k, 1], p_ref[k, 2], v_ref[k, 0],
                   v_ref[k, 1], v_ref[k, 2], a_ref[k, 0], a_ref[k, 1], a_ref[k, 2],
                   yaw_ref[0], q, external[k, 0], external[k, 1], external[k, 2])
        now = (step0 + k + 1) * q[DT]
        c = sdf_first(kinds, params, kinds.shape[0], p[0], p[1], p[2])
        i = row0 + k
        t[i], yaw[i], clearance[i] = now, math.atan2(rot[1, 0], rot[0, 0]), c
        for j in range(3):
            position[i, j], velocity[i, j] = p[j], v[j]
            acceleration[i, j], acceleration_cmd[i, j] = acc[j], a_ref[k, j]
        if c < radius:
            return k + 1, COLLISION
        if (p[0] < lo[0] or p[1] < lo[1] or p[2] < lo[2] or p[0] > hi[0] or p[1] > hi[1]
                or p[2] > hi[2]):
            return k + 1, OUT_OF_BOUNDS
        if math.sqrt((p[0] - goal[0]) ** 2 + (p[1] - goal[1]) ** 2
                     + (p[2] - goal[2]) ** 2) <= tolerance:
            return k + 1, SUCCESS
        if now >= time_limit:
            return k + 1, TIMEOUT
    return p_ref.shape[0], NONE
