"""Gymnasium environments over the same episode loop, stepped at the planning rate.

Registered ids: ``pilot/Quadrotor-v0`` and ``pilot/FixedWing-v0`` (registered when this
module is imported; ``gymnasium.make("pilot.sim.env:pilot/Quadrotor-v0")`` imports it).

Frames: the vectors of the observation and the action are in the student's **heading
frame relative to the vehicle** (see :mod:`pilot.data.schema`): h is gravity-aligned (z up)
with x along the body's heading (the yaw of ``rotation_wb``'s x axis, nothing else of the
attitude), ``R_wh`` its rotation to the world, and a world point p_w is
p_h = R_whᵀ (p_w − p_vehicle). Not the body frame: the quadrotor tilts while it accelerates
(~22° at its 4 m/s² limit, more on a jump in the plan), and a body-frame target would depend
on that tilt. So a student's output
(:mod:`pilot.planners.student`) is an action as it is, and the env flies it exactly as the
student planner would.

- Observation: a dict of sensor data only, the fields of
  :class:`~pilot.planners.Observation` with its vectors as its ``*_h`` properties:
  ``depth_m`` float32[k, H, W] (the last k z-depth frames, m, oldest first),
  ``velocity_h`` float32[3] (m/s), ``acceleration_h`` float32[3] (m/s², gravity excluded),
  ``goal_h`` float32[3] (goal relative to the vehicle, m) — all three in the heading frame —
  ``position_w`` float32[3] (odometry, m, world) and ``rotation_wb`` float32[3, 3]
  (odometry attitude, body to world; R_wh is the yaw rotation of its heading).
- Action: control points float32[M, m+1, n] (or the same M·(m+1)·n numbers flattened) in
  metres, heading frame, relative to the vehicle at the planning time: n = 3 for the
  quadrotor; n = 2 for the fixed-wing, in the horizontal plane (x along the heading, y
  left), the plane rotation being the top-left 2 × 2 block of R_wh. The world-frame plan is
  ``points_w = action @ R_wh[:n, :n]ᵀ + position_w[:n]`` (:func:`action_to_world`, the rule
  of the student planner), a piecewise Bézier of M segments of T_s s (its t = 0 is now); so
  zeros hold the vehicle where it is, and ``action[..., 0] = v·t`` flies straight ahead
  along the heading at v m/s, level whatever the tilt. Bounds: ±2 · max speed · M·T_s m
  per coordinate. A finite action outside these bounds is **clipped** to them (as
  Gymnasium's ``ClipAction`` would; an RL agent's Gaussian sample may stray past them) and
  ``info["action_clipped"]`` is True; the plan flown is the clipped one. An action that is
  not M·(m+1)·n numbers, or holds a NaN or an infinity, is refused with one
  :class:`~pilot.errors.ConfigError` (a ``ValueError``) and the episode is left as it was.
- Reward (our choice; the paper trains by imitation): metres of progress toward the goal
  per step, +10 on success, −10 on a collision or leaving the bounds.
- ``terminated`` on success, collision or out-of-bounds; ``truncated`` on the time limit.
- ``reset(seed=s)`` flies ``make_arena(platform, arena, s)`` with sensor seed ``s``; its
  ``info`` holds ``seed``. ``step``'s ``info``: ``outcome`` (None while flying) and
  ``control_points_w`` float64[M, m+1, n], the world-frame plan the action was flown as (m),
  and ``action_clipped`` (whether the action was clipped to ``action_space``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pilot.errors import ConfigError
from pilot.geometry.bezier import PiecewiseBezier
from pilot.planners.base import Observation, Plan
from pilot.sim.conditions import Conditions
from pilot.sim.episode import Episode, EpisodeConfig
from pilot.world import make_arena

TERMINAL_REWARD = {"success": 10.0, "collision": -10.0, "out_of_bounds": -10.0,
                   "timeout": 0.0}
OBSERVATION_KEYS = ("depth_m", "velocity_h", "acceleration_h", "goal_h", "position_w",
                    "rotation_wb")
ENV_IDS = {"quadrotor": "pilot/Quadrotor-v0", "fixedwing": "pilot/FixedWing-v0"}


def action_to_world(points_h: np.ndarray, observation: Observation) -> np.ndarray:
    """Control points float[..., n] relative to the vehicle, heading frame → world (m).

    The student planner's rule (:mod:`pilot.planners.student`): the top-left n × n block
    of ``observation.rotation_wh`` and the first n coordinates of its position (n = 3, or
    n = 2 for the fixed-wing's planar plans).
    """
    p = np.asarray(points_h, dtype=float)
    n = p.shape[-1]
    if n not in (2, 3):
        raise ConfigError(f"control points must have 2 or 3 coordinates, got {n}")
    return p @ observation.rotation_wh[:n, :n].T + observation.position_w[:n]


class PilotEnv(gym.Env):
    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, platform: str = "quadrotor", arena: str = "train",
                 config: EpisodeConfig | None = None,
                 conditions: Conditions | None = None) -> None:
        self.platform, self.arena_name = platform, arena
        self.config = config or EpisodeConfig()
        self.conditions = conditions  # wind, drift, latency, sensor (None: calm)
        make_arena(platform, arena, 0)  # fail now on a bad name
        probe = Episode(make_arena(platform, arena, 0), 0, platform, self.config)
        self.physics_hz, self.planning_hz = probe.vehicle.rate_hz, self.config.planning_hz
        self.basis = probe.basis
        reach = 2.0 * probe.vehicle.max_speed * self.basis.horizon
        self.action_space = spaces.Box(-reach, reach, self.basis.shape, np.float32)
        k, (h, w) = self.config.history, probe.camera.shape
        vec = spaces.Box(-np.inf, np.inf, (3,), np.float32)
        self.observation_space = spaces.Dict({
            "depth_m": spaces.Box(0.0, probe.camera.max_range_m, (k, h, w), np.float32),
            "velocity_h": vec, "acceleration_h": vec, "goal_h": vec, "position_w": vec,
            "rotation_wb": spaces.Box(-1.0, 1.0, (3, 3), np.float32)})
        self.episode: Episode | None = None

    def _obs(self, observation: Observation) -> dict[str, np.ndarray]:
        return {key: np.asarray(getattr(observation, key), dtype=np.float32)
                for key in OBSERVATION_KEYS}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        trial_seed = seed if seed is not None else int(self.np_random.integers(2**31 - 1))
        arena = make_arena(self.platform, self.arena_name, trial_seed)
        self.episode = Episode(arena, trial_seed, self.platform, self.config, self.conditions)
        self._last = self.episode.reset()
        return self._obs(self._last), {"seed": trial_seed}

    def check_action(self, action: Any) -> tuple[np.ndarray, bool]:
        """The action as float64[M, m+1, n] control points clipped to ``action_space``, and
        whether it was clipped; one ConfigError for a wrong size, non-numbers or a NaN/inf."""
        shape = self.basis.shape
        try:
            points = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"action must be {int(np.prod(shape))} numbers (control points "
                              f"{list(shape)}), got {type(action).__name__}") from None
        if points.size != int(np.prod(shape)):
            raise ConfigError(f"action must have shape {list(shape)} (or "
                              f"{int(np.prod(shape))} numbers), got {list(points.shape)}")
        points = points.reshape(shape)
        if not np.all(np.isfinite(points)):
            raise ConfigError("action control points must be finite (found NaN or inf)")
        low, high = self.action_space.low, self.action_space.high
        clipped = bool(np.any((points < low) | (points > high)))
        return (np.clip(points, low, high) if clipped else points), clipped

    def step(self, action):
        if self.episode is None or self.episode.done:
            raise RuntimeError("call reset() before step()")
        points_h, clipped = self.check_action(action)
        obs = self._last
        points_w = action_to_world(points_h, obs)
        plan = Plan(trajectory=PiecewiseBezier(points_w, self.basis.segment_duration))
        before = np.linalg.norm(obs.goal_h)
        nxt = self.episode.advance(plan)
        self._last = nxt if nxt is not None else self.episode.observation()
        outcome = self.episode.outcome
        reward = float(before - np.linalg.norm(self._last.goal_h))
        reward += TERMINAL_REWARD.get(outcome, 0.0)
        terminated = outcome in ("success", "collision", "out_of_bounds")
        truncated = outcome == "timeout"
        info = {"outcome": outcome, "control_points_w": points_w, "action_clipped": clipped}
        return self._obs(self._last), reward, terminated, truncated, info


def register_envs() -> None:
    for platform, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="pilot.sim.env:PilotEnv",
                         kwargs={"platform": platform})


register_envs()
