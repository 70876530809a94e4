import gymnasium as gym
import numpy as np
import pytest

from pilot.sim import EpisodeConfig
from pilot.sim.checks import check_env
from pilot.sim.env import PilotEnv

SMALL = EpisodeConfig(depth_height=16, depth_width=28)


@pytest.mark.parametrize("env_id", ["pilot/Quadrotor-v0", "pilot/FixedWing-v0"])
def test_registered_envs_pass_the_checker(env_id):
    env = gym.make(f"pilot.sim.env:{env_id}", config=SMALL)
    check_env(env.unwrapped)


def test_flying_at_the_goal_in_body_frame_makes_progress():
    env = PilotEnv("quadrotor", "sparse", SMALL)
    _, info = env.reset(seed=4)
    assert info["seed"] == 4
    basis = env.basis
    times = (np.arange(basis.num_segments)[:, None] + np.arange(6)[None] / 5) * 0.5
    forward = np.zeros(basis.shape, np.float32)
    forward[..., 0] = 1.0 * times  # 1 m/s along body x: toward the goal at the start
    _, reward, terminated, truncated, info = env.step(forward)
    assert reward > 0.0 and not terminated and not truncated and info["outcome"] is None


def test_checker_catches_a_privileged_observation():
    env = PilotEnv("quadrotor", "sparse", SMALL)
    env.observation_space.spaces["arena_sdf"] = env.observation_space.spaces["goal_b"]
    with pytest.raises(AssertionError, match="observation keys"):
        check_env(env)


def test_step_before_reset_and_bad_actions_are_refused():
    env = PilotEnv("fixedwing", "sparse", SMALL)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.action_space.shape, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(env.action_space.shape, np.nan, np.float32))
