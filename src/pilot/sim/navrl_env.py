"""NavRL's training environment over the harness's episode loop (docs/baselines.md): a
Gymnasium env with NavRL's observation, action and reward, at 10 Hz.

- Observation float32[152] and action float32[3] ∈ [0, 1] as
  :mod:`pilot.baselines.navrl.observation` defines them; the action becomes a velocity
  command, flown by the harness's tracker as every velocity planner's is.
- Rays: exact casts against the arena (as NavRL trains against ground truth), plus the arena's
  side walls (x, y bounds), which the evaluation map marks occupied (outside the map is
  occupied), so that training and evaluation see the same walls. No depth is rendered.
- Reward (``training=True``): NavRL's terms
  (:func:`~pilot.baselines.navrl.observation.reward_terms`) at 10 Hz: γ = 0.94 belongs to
  the learner; the smoothness weight is 0.1 × 0.016 / 0.1 = 0.016 (‖Δv‖ per step grows with
  the step); the height band is [min, max] of start and goal
  z. Terminated on a collision (the harness's exact check), on any ray under 0.3 m (NavRL's
  rule) or on leaving the bounds; **reaching the goal is not terminal** (NavRL's per-step
  reward is positive, so a terminal goal would pay the agent to avoid it): the episode
  truncates after ``max_steps`` (25 s), and ``info["is_success"]`` (read by SB3 as
  ``rollout/success_rate``) says whether it came within 0.5 m of the goal.
- ``training=False``: the harness's own rules (success at 0.5 m, its time limit), as
  ``pilot evaluate`` flies; the reward is still NavRL's. The held-out success rate of
  ``pilot train-rl`` is measured so.

``reset(seed=s)`` flies ``make_arena(platform, arena, s)``; without a seed the trial seed is
drawn from the env's generator (seeded by the first ``reset``), so a vector of envs seeded
``s + i`` replays.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pilot.baselines.navrl import observation as nav
from pilot.planners.base import Plan
from pilot.sim.episode import Episode, EpisodeConfig
from pilot.world import Arena, make_arena

SMOOTHNESS_WEIGHT_10HZ = 0.1 * 0.016 / 0.1
MAX_STEPS = 250
SUCCESS_RADIUS_M = 0.5
#: training flies until a collision or ``max_steps``: no success radius, no time limit
TRAINING_EPISODE = EpisodeConfig(depth_noise=False, goal_tolerance_m=1e-9,
                                 time_limit_factor=100.0)
EVALUATION_EPISODE = EpisodeConfig(depth_noise=False)


class RaysOnlyEpisode(Episode):
    """The episode loop without the depth render (NavRL's training sees rays only)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._blank = np.zeros(self.camera.shape, dtype=np.float32)

    def _render(self, state) -> np.ndarray:
        return self._blank


def training_rays(arena: Arena, position_w: np.ndarray, directions_w: np.ndarray) -> np.ndarray:
    """float[144] ray distances (m, ≤ 4): the arena's obstacles and its side walls."""
    origins = np.repeat(np.asarray(position_w, float)[None], len(directions_w), axis=0)
    hits = arena.raycast(origins, directions_w, nav.RAY_RANGE_M)
    walls = nav.box_distances(position_w, directions_w, arena.bounds.lo[:2], arena.bounds.hi[:2])
    return np.minimum(np.minimum(hits, walls), nav.RAY_RANGE_M)


class NavRLEnv(gym.Env):
    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, arena: str = "varied", platform: str = "quadrotor",
                 training: bool = True, max_steps: int = MAX_STEPS,
                 smoothness_weight: float = SMOOTHNESS_WEIGHT_10HZ,
                 action_limit: float = nav.ACTION_LIMIT_MPS) -> None:
        make_arena(platform, arena, 0)  # fail now on a bad name
        self.platform, self.arena_name, self.training = platform, arena, bool(training)
        self.max_steps, self.smoothness_weight = int(max_steps), float(smoothness_weight)
        self.action_limit = float(action_limit)
        self.config = TRAINING_EPISODE if self.training else EVALUATION_EPISODE
        self.observation_space = spaces.Box(-np.inf, np.inf, (nav.OBSERVATION_SIZE,),
                                            np.float32)
        self.action_space = spaces.Box(0.0, 1.0, (3,), np.float32)
        self._dirs_g = nav.ray_directions_g()
        self.episode: Episode | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        trial_seed = seed if seed is not None else int(self.np_random.integers(2**31 - 1))
        self.arena = arena = make_arena(self.platform, self.arena_name, trial_seed)
        self.episode = RaysOnlyEpisode(arena, trial_seed, self.platform, self.config)
        self.episode.reset()
        self.rotation_wg = nav.goal_frame(arena.start, arena.goal)
        self.directions_w = self._dirs_g @ self.rotation_wg.T
        z = (arena.start[2], arena.goal[2])
        self.z_band = (min(z), max(z))
        self.steps, self.reached = 0, False
        state = self.episode.vehicle.state
        self.previous_velocity = state.velocity_w.copy()
        observation, _ = self._observe()
        return observation, {"seed": trial_seed}

    def _observe(self) -> tuple[np.ndarray, np.ndarray]:
        state = self.episode.vehicle.state
        distances = training_rays(self.arena, state.position_w, self.directions_w)
        s = nav.state_vector(state.position_w, state.velocity_w, self.arena.goal,
                             self.rotation_wg)
        return nav.observation_vector(s, distances), distances

    def step(self, action):
        if self.episode is None or self.episode.done:
            raise RuntimeError("call reset() before step()")
        command = nav.velocity_command(action, self.rotation_wg, self.episode.vehicle.max_speed,
                                       self.action_limit)
        self.episode.advance(Plan(velocity_command_w=command))
        self.steps += 1
        state = self.episode.vehicle.state
        observation, distances = self._observe()
        terms = nav.reward_terms(state.position_w, state.velocity_w, self.previous_velocity,
                                 self.arena.goal, distances, self.z_band, self.smoothness_weight)
        self.previous_velocity = state.velocity_w.copy()
        outcome = self.episode.outcome
        if self.training:
            near = np.linalg.norm(state.position_w - self.arena.goal) <= SUCCESS_RADIUS_M
            self.reached = self.reached or bool(near)
            if outcome is None and float(distances.min()) < nav.RAY_COLLISION_M:
                outcome = "ray_collision"
            terminated = outcome is not None
            truncated = not terminated and self.steps >= self.max_steps
        else:
            self.reached = outcome == "success"
            terminated = outcome in ("success", "collision", "out_of_bounds")
            truncated = outcome == "timeout"
        info = {"outcome": outcome}
        if terminated or truncated:
            info["is_success"] = self.reached
        return observation, float(sum(terms.values())), terminated, truncated, info
