"""NavRL's training environment for many scenes at once (docs/baselines.md):
:class:`NavRLVectorEnv`, a Gymnasium ``VectorEnv`` whose scenes step together in numba.

Each of its ``num_envs`` scenes flies what :class:`~pilot.sim.navrl_env.NavRLEnv` flies with
``training=True``: the default rigid quadrotor at 200 Hz under its SE(3) tracker
(:mod:`pilot.vehicles.quadrotor`), the episode loop's yaw rule and judge (collision, out of
bounds, success, timeout: :mod:`pilot.sim.episode`), the velocity command held for one
0.1 s decision, the 144 rays against the scene and its side walls, NavRL's reward and the
single env's terminations. What differs is only where it runs: one numba call flies every
scene's 20 physics steps, one casts every scene's rays and sums its reward, and Python is
left the resets. ``tests/sim/test_navrl_vector.py`` holds it to Gymnasium's
``SyncVectorEnv`` of the single env for the same seeds and actions (observations and rewards
to rounding, terminations, truncations and infos equal).

- **Autoreset**: Gymnasium's ``SAME_STEP``, as ``SyncVectorEnv(..., autoreset_mode=SAME_STEP)``
  gives: a scene that ends is reset in the same step; the step returns its new first
  observation, ``infos["final_obs"]`` (an object array) the ended episode's last one and
  ``infos["final_info"]`` its ``outcome`` and ``is_success``.
- **Seeds**: ``reset(seed=s)`` flies scene i at trial seed s + i and seeds its generator
  from s + i, as ``NavRLEnv.reset(seed=s + i)`` does; each later episode's trial seed is
  drawn from that generator, as the single env's unseeded ``reset()`` draws it.
- **Scope**: the quadrotor (NavRL's vehicle) with its default config, and the training
  form only: held-out evaluation flies the single env under the harness's rules.

Shapes: observations float32[num_envs, 152], actions float[num_envs, 3] in [0, 1]
(clipped), rewards float64[num_envs]. Arrays named ``_w`` are in the world frame, metres
and seconds.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numba import njit

from pilot.baselines.navrl import observation as nav
from pilot.errors import ConfigError
from pilot.geometry.frames import rotation_z
from pilot.sim.flight import yaw_rule
from pilot.sim.navrl_env import (
    MAX_STEPS,
    SMOOTHNESS_WEIGHT_10HZ,
    SUCCESS_RADIUS_M,
    TRAINING_EPISODE,
)
from pilot.vehicles.quadrotor import Quadrotor
from pilot.vehicles.rigid import DT, rigid_step
from pilot.world import make_arena
from pilot.world.kernels import PARAM_WIDTH, bounding_spheres, hit_first, sdf_first

#: outcome codes of the kernels, indexing :data:`OUTCOMES`
NONE, COLLISION, OUT_OF_BOUNDS, SUCCESS, TIMEOUT, RAY_COLLISION = range(6)
OUTCOMES = (None, "collision", "out_of_bounds", "success", "timeout", "ray_collision")
@njit(cache=True)
def fly_decision(p, v, acc, rot, rate, yaw_ref, physics_steps, actions, rot_wg, kinds,
                 params, counts, lo, hi, goal, tolerance, time_limit, q, yaw_step, lookahead,
                 radius, steps_per_plan, action_limit, max_speed, outcome):
    """One 0.1 s decision for every scene b, in place: the action becomes the velocity
    command (``navrl.observation.velocity_command``), held over ``steps_per_plan`` physics
    steps as the episode loop flies a constant-velocity plan, each step judged in its order;
    ``outcome[b]`` gets the first verdict (``NONE`` if none), where scene b stops."""
    for b in range(p.shape[0]):
        outcome[b] = NONE
        g0 = (2.0 * min(max(actions[b, 0], 0.0), 1.0) - 1.0) * action_limit
        g1 = (2.0 * min(max(actions[b, 1], 0.0), 1.0) - 1.0) * action_limit
        g2 = (2.0 * min(max(actions[b, 2], 0.0), 1.0) - 1.0) * action_limit
        r = rot_wg[b]
        cx = r[0, 0] * g0 + r[0, 1] * g1 + r[0, 2] * g2
        cy = r[1, 0] * g0 + r[1, 1] * g1 + r[1, 2] * g2
        cz = r[2, 0] * g0 + r[2, 1] * g1 + r[2, 2] * g2
        speed = math.sqrt(cx * cx + cy * cy + cz * cz)
        if speed > max_speed:
            cx, cy, cz = cx * (max_speed / speed), cy * (max_speed / speed), \
                cz * (max_speed / speed)
        p0x, p0y, p0z = p[b, 0], p[b, 1], p[b, 2]
        for k in range(steps_per_plan):
            tau = k * q[DT]
            ahead = tau + lookahead
            yaw_ref[b] = yaw_rule(yaw_ref[b], p0x + cx * ahead - p[b, 0],
                                  p0y + cy * ahead - p[b, 1], yaw_step)
            rigid_step(p[b], v[b], acc[b], rot[b], rate[b], p0x + cx * tau, p0y + cy * tau,
                       p0z + cz * tau, cx, cy, cz, 0.0, 0.0, 0.0, yaw_ref[b], q, 0.0, 0.0,
                       0.0)
            physics_steps[b] += 1
            clearance = sdf_first(kinds[b], params[b], counts[b], p[b, 0], p[b, 1], p[b, 2])
            if clearance < radius:
                outcome[b] = COLLISION
            elif (p[b, 0] < lo[b, 0] or p[b, 1] < lo[b, 1] or p[b, 2] < lo[b, 2]
                  or p[b, 0] > hi[b, 0] or p[b, 1] > hi[b, 1] or p[b, 2] > hi[b, 2]):
                outcome[b] = OUT_OF_BOUNDS
            elif math.sqrt((p[b, 0] - goal[b, 0]) ** 2 + (p[b, 1] - goal[b, 1]) ** 2
                           + (p[b, 2] - goal[b, 2]) ** 2) <= tolerance:
                outcome[b] = SUCCESS
            elif physics_steps[b] * q[DT] >= time_limit[b]:
                outcome[b] = TIMEOUT
            if outcome[b] != NONE:
                break


@njit(cache=True)
def observe(rows, p, v, previous_v, goal, rot_wg, directions_w, kinds, params, centre,
            radius, counts, lo, hi, z_band, smoothness_weight, observation, distances,
            reward):
    """For each scene b in ``rows``: its 144 ray distances (m, ≤ 4: the scene and its side
    walls, as ``navrl_env.training_rays``), its observation (``navrl.observation``) and
    NavRL's reward (the sum of ``navrl.observation.reward_terms``, in their order)."""
    for b in rows:
        ox, oy, oz = p[b, 0], p[b, 1], p[b, 2]
        log_sum = 0.0
        for n in range(nav.NUM_RAYS):
            dx, dy, dz = directions_w[b, n, 0], directions_w[b, n, 1], directions_w[b, n, 2]
            d = hit_first(kinds[b], params[b], centre[b], radius[b], counts[b],
                          nav.RAY_RANGE_M, ox, oy, oz, dx, dy, dz)
            tx = (hi[b, 0] - ox) / dx if dx > 0 else ((lo[b, 0] - ox) / dx if dx < 0
                                                      else math.inf)
            ty = (hi[b, 1] - oy) / dy if dy > 0 else ((lo[b, 1] - oy) / dy if dy < 0
                                                      else math.inf)
            d = min(min(d, max(min(tx, ty), 0.0)), nav.RAY_RANGE_M)
            distances[b, n] = d
            observation[b, nav.STATE_SIZE + n] = nav.RAY_RANGE_M - d
            log_sum += math.log(max(d, 1e-6))
        tx, ty, tz = goal[b, 0] - ox, goal[b, 1] - oy, goal[b, 2] - oz
        norm = max(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-6)
        ux, uy, uz = tx / norm, ty / norm, tz / norm
        r = rot_wg[b]
        for i in range(3):  # R_gᵀ (goal − p)/‖·‖ and R_gᵀ v
            observation[b, i] = r[0, i] * ux + r[1, i] * uy + r[2, i] * uz
            observation[b, 5 + i] = r[0, i] * v[b, 0] + r[1, i] * v[b, 1] + r[2, i] * v[b, 2]
        observation[b, 3], observation[b, 4] = math.hypot(tx, ty), tz
        z, z_lo, z_hi = p[b, 2], z_band[b, 0], z_band[b, 1]
        height = (z - (z_hi + 0.2)) ** 2 if z > z_hi + 0.2 else \
            (((z_lo - 0.2) - z) ** 2 if z < z_lo - 0.2 else 0.0)
        jerk = math.sqrt((v[b, 0] - previous_v[b, 0]) ** 2 + (v[b, 1] - previous_v[b, 1]) ** 2
                         + (v[b, 2] - previous_v[b, 2]) ** 2)
        reward[b] = (0.0 + (v[b, 0] * ux + v[b, 1] * uy + v[b, 2] * uz) + 1.0
                     + log_sum / nav.NUM_RAYS + math.log(nav.RAY_RANGE_M)
                     - smoothness_weight * jerk - 8.0 * height)


class NavRLVectorEnv(VectorEnv):
    """``num_envs`` NavRL training scenes stepped together (see the module docstring)."""

    metadata: ClassVar[dict] = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}
    render_mode = None

    def __init__(self, num_envs: int, arena: str = "varied", max_steps: int = MAX_STEPS,
                 smoothness_weight: float = SMOOTHNESS_WEIGHT_10HZ,
                 action_limit: float = nav.ACTION_LIMIT_MPS) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError(f"NavRLVectorEnv: num_envs must be an integer ≥ 1, got "
                              f"{num_envs!r}")
        make_arena("quadrotor", arena, 0)  # fail now on a bad name
        self.num_envs, self.arena_name = num_envs, arena
        self.max_steps, self.smoothness_weight = int(max_steps), float(smoothness_weight)
        self.action_limit = float(action_limit)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (nav.OBSERVATION_SIZE,),
                                                   np.float32)
        self.single_action_space = spaces.Box(0.0, 1.0, (3,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        config = TRAINING_EPISODE
        self.vehicle = Quadrotor()
        self.steps_per_plan = self.vehicle.rate_hz // config.planning_hz
        self.tolerance_m = float(config.goal_tolerance_m)
        self.time_limit_factor = config.time_limit_factor
        self._yaw_step = config.yaw_rate_max * self.vehicle.dt
        self._lookahead_s = config.lookahead_s
        self._dirs_g = nav.ray_directions_g()
        b = num_envs
        self.position_w, self.velocity_w, self.acceleration_w = (np.zeros((b, 3)) for _ in
                                                                 range(3))
        self.rotation_wb = np.tile(np.eye(3), (b, 1, 1))
        self.body_rate = np.zeros((b, 3))
        self.yaw_ref = np.zeros(b)
        self.physics_steps = np.zeros(b, dtype=np.int64)
        self.steps = np.zeros(b, dtype=np.int64)
        self.reached = np.zeros(b, dtype=bool)
        self.previous_velocity_w = np.zeros((b, 3))
        self.rotation_wg = np.tile(np.eye(3), (b, 1, 1))
        self.directions_w = np.zeros((b, nav.NUM_RAYS, 3))
        self.goal_w, self.lo_w, self.hi_w = (np.zeros((b, 3)) for _ in range(3))
        self.z_band = np.zeros((b, 2))
        self.time_limit_s = np.zeros(b)
        self._slots(1)
        self._rngs: list[np.random.Generator | None] = [None] * b
        self._observation = np.zeros((b, nav.OBSERVATION_SIZE), dtype=np.float32)
        self._distances = np.zeros((b, nav.NUM_RAYS))
        self._reward = np.zeros(b)
        self._outcome = np.zeros(b, dtype=np.int64)
        self._started = False

    def _slots(self, capacity: int) -> None:
        """(Re)allocate each scene's primitive slots for ``capacity`` primitives, keeping
        what they hold."""
        b, old = self.num_envs, getattr(self, "_kinds", None)
        kinds, params = np.zeros((b, capacity), np.int64), np.zeros((b, capacity, PARAM_WIDTH))
        centre, radius = np.zeros((b, capacity, 3)), np.zeros((b, capacity))
        if old is not None:
            n = old.shape[1]
            kinds[:, :n], params[:, :n] = self._kinds, self._params
            centre[:, :n], radius[:, :n] = self._centre, self._radius
        else:
            self._counts = np.zeros(b, dtype=np.int64)
        self._kinds, self._params, self._centre, self._radius = kinds, params, centre, radius

    def _reset_scene(self, b: int, seed: int | None) -> int:
        """Start scene b's next episode (the single env's ``reset``); returns its trial
        seed."""
        if seed is not None:
            self._rngs[b], _ = seeding.np_random(seed)
        elif self._rngs[b] is None:
            self._rngs[b], _ = seeding.np_random()
        trial = int(seed) if seed is not None else int(self._rngs[b].integers(2**31 - 1))
        arena = make_arena("quadrotor", self.arena_name, trial)
        kinds, params, lo, hi = arena.packed
        n = len(kinds)
        if n > self._kinds.shape[1]:
            self._slots(n)
        self._counts[b] = n
        self._kinds[b, :n], self._params[b, :n] = kinds, params
        self._centre[b, :n], self._radius[b, :n] = bounding_spheres(lo, hi)
        yaw = arena.start_heading
        self.position_w[b] = arena.start
        self.velocity_w[b] = arena.start_speed * np.array([math.cos(yaw), math.sin(yaw), 0.0])
        self.acceleration_w[b], self.body_rate[b] = 0.0, 0.0
        self.rotation_wb[b] = rotation_z(yaw)
        self.yaw_ref[b] = yaw
        self.physics_steps[b] = self.steps[b] = 0
        self.reached[b] = False
        self.previous_velocity_w[b] = self.velocity_w[b]
        self.rotation_wg[b] = r_wg = nav.goal_frame(arena.start, arena.goal)
        self.directions_w[b] = self._dirs_g @ r_wg.T
        self.goal_w[b], self.lo_w[b], self.hi_w[b] = arena.goal, arena.bounds.lo, \
            arena.bounds.hi
        self.z_band[b] = sorted((arena.start[2], arena.goal[2]))
        distance = float(np.linalg.norm(arena.goal - arena.start))
        self.time_limit_s[b] = self.time_limit_factor * distance / self.vehicle.max_speed
        self._observe(np.array([b]))
        return trial

    def _observe(self, rows: np.ndarray) -> None:
        observe(rows, self.position_w, self.velocity_w, self.previous_velocity_w, self.goal_w,
                self.rotation_wg, self.directions_w, self._kinds, self._params, self._centre,
                self._radius, self._counts, self.lo_w, self.hi_w, self.z_band,
                self.smoothness_weight, self._observation, self._distances, self._reward)

    def reset(self, *, seed: int | list[int] | None = None,
              options: dict[str, Any] | None = None):
        """Start every scene: ``seed`` an int s (scene i at s + i), a list of one seed per
        scene, or None (each scene's own generator, fresh entropy the first time)."""
        if seed is None or isinstance(seed, int | np.integer):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"NavRLVectorEnv.reset: {len(seeds)} seeds for "
                                  f"{self.num_envs} scenes")
        trials = [self._reset_scene(b, s) for b, s in enumerate(seeds)]
        self._started = True
        return self._observation.copy(), {"seed": np.array(trials, dtype=np.int64),
                                          "_seed": np.ones(self.num_envs, dtype=bool)}

    def step(self, actions):
        """Fly one decision in every scene; Gymnasium's ``(observations, rewards,
        terminations, truncations, infos)`` with ``SAME_STEP`` autoreset."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=float)
        if a.shape != (self.num_envs, 3):
            raise ConfigError(f"NavRLVectorEnv.step: actions must be float[{self.num_envs}, 3], "
                              f"got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(a), axis=1))[0])
            raise ConfigError(f"NavRLVectorEnv.step: scene {bad}'s action is not finite: "
                              f"{a[bad]}")
        fly_decision(self.position_w, self.velocity_w, self.acceleration_w, self.rotation_wb,
                     self.body_rate, self.yaw_ref, self.physics_steps, a, self.rotation_wg,
                     self._kinds, self._params, self._counts, self.lo_w, self.hi_w,
                     self.goal_w, self.tolerance_m, self.time_limit_s, self.vehicle.constants,
                     self._yaw_step, self._lookahead_s, self.vehicle.radius_m,
                     self.steps_per_plan, self.action_limit, self.vehicle.max_speed,
                     self._outcome)
        self._observe(np.arange(self.num_envs))
        rewards = self._reward.copy()
        self.previous_velocity_w[:] = self.velocity_w
        self.steps += 1
        near = np.linalg.norm(self.position_w - self.goal_w, axis=1) <= SUCCESS_RADIUS_M
        self.reached |= near
        outcome = self._outcome
        outcome[(outcome == NONE) & (self._distances.min(axis=1) < nav.RAY_COLLISION_M)] = \
            RAY_COLLISION
        terminated = outcome != NONE
        truncated = ~terminated & (self.steps >= self.max_steps)
        ended = terminated | truncated
        codes = np.array(OUTCOMES, dtype=object)[outcome]
        infos: dict[str, Any] = {}
        if not ended.all():  # Gymnasium's infos hold a key only where some scene has it
            infos.update(outcome=np.where(ended, None, codes), _outcome=~ended)
        if ended.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            success = self.reached & ended  # before the resets clear it
            seeds = np.zeros(self.num_envs, dtype=np.int64)
            for b in np.flatnonzero(ended):
                final_obs[b] = self._observation[b].copy()
                seeds[b] = self._reset_scene(int(b), None)
            infos.update(final_obs=final_obs, _final_obs=ended.copy(),
                         final_info={"outcome": np.where(ended, codes, None),
                                     "_outcome": ended.copy(),
                                     "is_success": success, "_is_success": ended.copy()},
                         _final_info=ended.copy(), seed=seeds, _seed=ended.copy())
        return self._observation.copy(), rewards, terminated, truncated, infos
