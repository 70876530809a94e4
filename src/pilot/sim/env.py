"""Gymnasium environments over the same episode loop, stepped at the planning rate.

Registered ids: ``pilot/Quadrotor-v0`` and ``pilot/FixedWing-v0`` (registered when this
module is imported; ``gymnasium.make("pilot.sim.env:pilot/Quadrotor-v0")`` imports it).

- Observation: a dict of the :class:`~pilot.planners.Observation` fields (sensor data
  only): ``depth_m`` float32[k, H, W], ``velocity_b``, ``acceleration_b``, ``goal_b``,
  ``position_w`` float32[3], ``rotation_wb`` float32[3, 3].
- Action: control points float32[M, m+1, n] in metres, body frame, relative to the vehicle
  (n = 3 quadrotor; n = 2 fixed-wing, in the horizontal plane along its heading) — the
  student's output convention.
- Reward (our choice; the paper trains by imitation): metres of progress toward the goal
  per step, +10 on success, −10 on a collision or leaving the bounds.
- ``terminated`` on success, collision or out-of-bounds; ``truncated`` on the time limit.
- ``reset(seed=s)`` flies ``make_arena(platform, arena, s)`` with sensor seed ``s``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pilot.errors import ConfigError
from pilot.geometry.bezier import PiecewiseBezier
from pilot.geometry.frames import points_body_to_world
from pilot.planners.base import Observation, Plan
from pilot.sim.episode import Episode, EpisodeConfig
from pilot.world import make_arena

TERMINAL_REWARD = {"success": 10.0, "collision": -10.0, "out_of_bounds": -10.0,
                   "timeout": 0.0}
OBSERVATION_KEYS = ("depth_m", "velocity_b", "acceleration_b", "goal_b", "position_w",
                    "rotation_wb")
ENV_IDS = {"quadrotor": "pilot/Quadrotor-v0", "fixedwing": "pilot/FixedWing-v0"}


class PilotEnv(gym.Env):
    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, platform: str = "quadrotor", arena: str = "train",
                 config: EpisodeConfig | None = None) -> None:
        self.platform, self.arena_name = platform, arena
        self.config = config or EpisodeConfig()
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
            "velocity_b": vec, "acceleration_b": vec, "goal_b": vec, "position_w": vec,
            "rotation_wb": spaces.Box(-1.0, 1.0, (3, 3), np.float32)})
        self.episode: Episode | None = None

    def _obs(self, observation: Observation) -> dict[str, np.ndarray]:
        return {key: np.asarray(getattr(observation, key), dtype=np.float32)
                for key in OBSERVATION_KEYS}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        trial_seed = seed if seed is not None else int(self.np_random.integers(2**31 - 1))
        arena = make_arena(self.platform, self.arena_name, trial_seed)
        self.episode = Episode(arena, trial_seed, self.platform, self.config)
        self._last = self.episode.reset()
        return self._obs(self._last), {"seed": trial_seed}

    def step(self, action):
        if self.episode is None or self.episode.done:
            raise RuntimeError("call reset() before step()")
        points_b = np.asarray(action, dtype=float).reshape(self.basis.shape)
        if not np.all(np.isfinite(points_b)):
            raise ConfigError("action control points must be finite")
        obs = self._last
        points_w = points_body_to_world(points_b, obs.position_w, obs.rotation_wb)
        plan = Plan(trajectory=PiecewiseBezier(points_w, self.basis.segment_duration))
        before = np.linalg.norm(obs.goal_b)
        nxt = self.episode.advance(plan)
        self._last = nxt if nxt is not None else self.episode.observation()
        outcome = self.episode.outcome
        reward = float(before - np.linalg.norm(self._last.goal_b))
        reward += TERMINAL_REWARD.get(outcome, 0.0)
        terminated = outcome in ("success", "collision", "out_of_bounds")
        truncated = outcome == "timeout"
        return self._obs(self._last), reward, terminated, truncated, {"outcome": outcome}


def register_envs() -> None:
    for platform, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="pilot.sim.env:PilotEnv",
                         kwargs={"platform": platform})


register_envs()
