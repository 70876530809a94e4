"""NavRL's observation and reward (docs/baselines.md), shared by the
training environment (:mod:`pilot.sim.navrl_env`) and the planner.

**Goal frame g**, fixed per trial: x_g = the start → goal direction levelled (z = 0),
z_g = world z, y_g = z_g × x_g. ``R_wg`` float[3, 3] maps g to the world.

**Observation** float32[152] = [state (8), lidar (144)]:

- state: [R_gᵀ(goal − p)/‖goal − p‖ (3, unit), ‖(goal − p)_xy‖ (1, m), (goal − p)_z (1, m),
  R_gᵀ v (3, m/s)];
- lidar: 144 rays, h = 0…35 outer at h·10° counter-clockwise from x_g, v = 0…3 inner at
  elevations −10°, 0°, +10°, +20°; value = 4 − min(hit distance, 4) m (0 free, → 4 at
  contact). The network reads it as an image 1 × 36 × 4. The rays are fixed in g, so in the
  world: the policy never sees its yaw.

NavRL's dynamic-obstacle input (5 × 10) is all zeros in PILOT's static arenas; the network
adds it itself (:mod:`pilot.baselines.navrl.network`).

**Action** a ∈ [0, 1]³ (a Beta sample or mean): v_g = (2a − 1)·``action_limit``, then
v_w = R_wg v_g, its norm clipped to the vehicle's max speed (a harness departure: NavRL's
box reaches √3 × 2 m/s).
"""

from __future__ import annotations

import math

import numba
import numpy as np

RAY_RANGE_M = 4.0
HORIZONTAL_RAYS = 36
ELEVATIONS_DEG = (-10.0, 0.0, 10.0, 20.0)
NUM_RAYS = HORIZONTAL_RAYS * len(ELEVATIONS_DEG)
STATE_SIZE = 8
OBSERVATION_SIZE = STATE_SIZE + NUM_RAYS
ACTION_LIMIT_MPS = 2.0
#: the static-collision rule of NavRL's training: any ray shorter than this (m)
RAY_COLLISION_M = 0.3
#: the map march (``occupancyMap.cpp:castRay``): samples i·0.1 m, i = 1…39
MARCH_STEP_M = 0.1
MARCH_SAMPLES = 39


def goal_frame(start_w: np.ndarray, goal_w: np.ndarray) -> np.ndarray:
    """R_wg float[3, 3] (columns x_g, y_g, z_g in the world) of a start → goal pair (m)."""
    d = np.asarray(goal_w, float) - np.asarray(start_w, float)
    heading = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-9 else 0.0
    c, s = math.cos(heading), math.sin(heading)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ray_directions_g() -> np.ndarray:
    """float[144, 3] unit ray directions in g, h outer and elevation inner."""
    psi = np.radians(10.0 * np.arange(HORIZONTAL_RAYS))[:, None]
    e = np.radians(np.asarray(ELEVATIONS_DEG))[None, :]
    dirs = np.stack(np.broadcast_arrays(np.cos(e) * np.cos(psi), np.cos(e) * np.sin(psi),
                                        np.sin(e)), -1)
    return dirs.reshape(NUM_RAYS, 3)


def state_vector(position_w: np.ndarray, velocity_w: np.ndarray, goal_w: np.ndarray,
                 rotation_wg: np.ndarray) -> np.ndarray:
    """float[8] NavRL's drone state (see the module docstring)."""
    to_goal = np.asarray(goal_w, float) - np.asarray(position_w, float)
    distance = max(float(np.linalg.norm(to_goal)), 1e-6)
    r_gw = rotation_wg.T
    return np.concatenate([r_gw @ (to_goal / distance), [math.hypot(to_goal[0], to_goal[1]),
                                                          to_goal[2]],
                           r_gw @ np.asarray(velocity_w, float)])


def lidar_values(distances_m: np.ndarray) -> np.ndarray:
    """float[144] value = 4 − min(distance, 4) of ray distances (m; ``inf`` for no hit)."""
    return RAY_RANGE_M - np.minimum(np.asarray(distances_m, float), RAY_RANGE_M)


def observation_vector(state: np.ndarray, distances_m: np.ndarray) -> np.ndarray:
    """float32[152] the policy's input: the state and the lidar values."""
    return np.concatenate([state, lidar_values(distances_m)]).astype(np.float32)


def velocity_command(action: np.ndarray, rotation_wg: np.ndarray, max_speed: float,
                     action_limit: float = ACTION_LIMIT_MPS) -> np.ndarray:
    """float[3] world velocity (m/s) of an action in [0, 1]³ (clipped to it first)."""
    a = np.clip(np.asarray(action, float).reshape(3), 0.0, 1.0)
    v_w = rotation_wg @ ((2.0 * a - 1.0) * action_limit)
    speed = float(np.linalg.norm(v_w))
    return v_w * (max_speed / speed) if speed > max_speed else v_w


def box_distances(origin_w: np.ndarray, directions_w: np.ndarray, lo_xy: np.ndarray,
                  hi_xy: np.ndarray) -> np.ndarray:
    """float[N] distance (m) along each ray from ``origin_w`` (inside the box) to the box's
    side walls x ∈ [lo, hi], y ∈ [lo, hi] (``inf`` for a vertical ray): the walls the map
    marks occupied at evaluation, so training rays see them too."""
    d = np.asarray(directions_w, float)[:, :2]
    o = np.asarray(origin_w, float)[:2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d > 0, (hi_xy - o) / d, np.where(d < 0, (lo_xy - o) / d, np.inf))
    return np.maximum(t.min(axis=1), 0.0)


@numba.njit(cache=True)
def march_rays(inflated, lo, resolution, origin, directions):
    """float[N] NavRL's deployed ray cast (``occupancyMap.cpp:castRay``): sample each ray at
    i·0.1 m, i = 1…39, in the inflated map; the first occupied sample, or one beyond the
    map's side walls (x, y), is the hit at that distance; none: 4 m. A ray that leaves the
    map through its floor or ceiling stops there unhit (a departure from upstream, where
    outside is occupied everywhere): the training rays meet no floor and no ceiling."""
    nx, ny, nz = inflated.shape
    out = np.full(directions.shape[0], RAY_RANGE_M)
    for n in range(directions.shape[0]):
        for i in range(1, MARCH_SAMPLES + 1):
            s = i * MARCH_STEP_M
            iz = math.floor((origin[2] + s * directions[n, 2] - lo[2]) / resolution)
            if iz < 0 or iz >= nz:
                break
            ix = math.floor((origin[0] + s * directions[n, 0] - lo[0]) / resolution)
            iy = math.floor((origin[1] + s * directions[n, 1] - lo[1]) / resolution)
            if ix < 0 or iy < 0 or ix >= nx or iy >= ny or inflated[ix, iy, iz]:
                out[n] = s
                break
    return out


def front_gate(lidar: np.ndarray) -> bool:
    """NavRL's gating (``navigation.py``): True when a ray of the front ±90° (the first 9 and
    last 9 horizontal beams), the −10° beam excluded, reads ≥ 0.2 (a hit within 3.8 m)."""
    grid = np.asarray(lidar).reshape(HORIZONTAL_RAYS, len(ELEVATIONS_DEG))
    front = np.concatenate([grid[:9, 1:], grid[-9:, 1:]])
    return bool(np.any(front >= 0.2))


def height_penalty(z_m: float, z_lo_m: float, z_hi_m: float) -> float:
    """NavRL's height-band penalty (m²): squared excursion beyond [z_lo − 0.2, z_hi + 0.2]."""
    if z_m > z_hi_m + 0.2:
        return (z_m - (z_hi_m + 0.2)) ** 2
    if z_m < z_lo_m - 0.2:
        return ((z_lo_m - 0.2) - z_m) ** 2
    return 0.0


def reward_terms(position_w: np.ndarray, velocity_w: np.ndarray, previous_velocity_w: np.ndarray,
                 goal_w: np.ndarray, distances_m: np.ndarray, z_band_m: tuple[float, float],
                 smoothness_weight: float) -> dict[str, float]:
    """NavRL's per-step reward terms (``env.py``), at the harness's 10 Hz (the smoothness
    weight scaled by dt, see :mod:`pilot.sim.navrl_env`); their sum is the reward.

    ``velocity``: v·ĝ (m/s); ``alive``: 1; ``rays``: mean log(clamp(d, 1e-6, 4)) over the 144
    rays; ``dynamic``: log 4 (no moving obstacle in range, as NavRL's static scenes);
    ``smoothness``: −w‖v − v_prev‖; ``height``: −8 × :func:`height_penalty`.
    """
    to_goal = np.asarray(goal_w, float) - np.asarray(position_w, float)
    unit = to_goal / max(float(np.linalg.norm(to_goal)), 1e-6)
    d = np.clip(np.asarray(distances_m, float), 1e-6, RAY_RANGE_M)
    return {
        "velocity": float(np.asarray(velocity_w, float) @ unit),
        "alive": 1.0,
        "rays": float(np.mean(np.log(d))),
        "dynamic": math.log(RAY_RANGE_M),
        "smoothness": -smoothness_weight * float(np.linalg.norm(
            np.asarray(velocity_w, float) - np.asarray(previous_velocity_w, float))),
        "height": -8.0 * height_penalty(float(position_w[2]), *z_band_m),
    }
