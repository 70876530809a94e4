"""NavRL's training env: Gymnasium's checker, replay, the reward as its terms, and the goal
that ends a trial only under the harness's rules."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from pilot.baselines.navrl import observation as nav
from pilot.sim.navrl_env import MAX_STEPS, NavRLEnv, training_rays
from pilot.world import make_arena


def clear_line_seed() -> int:
    """The first Sparse seed whose start → goal line keeps 0.8 m from every obstacle."""
    for seed in range(100):
        arena = make_arena("quadrotor", "sparse", seed)
        line = arena.start + np.linspace(0, 1, 200)[:, None] * (arena.goal - arena.start)
        if arena.sdf(line).min() > 0.8:
            return seed
    raise AssertionError("no clear Sparse seed")


def toward_goal(observation: np.ndarray, speed: float = 1.5) -> np.ndarray:
    """The action that flies at ``speed`` straight at the goal (the state's unit direction)."""
    return 0.5 + 0.5 * (speed / nav.ACTION_LIMIT_MPS) * observation[:3]


def test_gymnasium_accepts_the_env():
    check_env(NavRLEnv(), skip_render_check=True)


def test_a_seed_replays_and_the_reward_is_the_sum_of_its_terms():
    runs = []
    for _ in range(2):
        env = NavRLEnv()
        obs, info = env.reset(seed=7)
        rows = [obs]
        for _ in range(15):
            previous = env.episode.vehicle.state.velocity_w.copy()
            obs, reward, terminated, truncated, _ = env.step(np.array([0.9, 0.5, 0.5]))
            state = env.episode.vehicle.state
            d = training_rays(env.arena, state.position_w, env.directions_w)
            terms = nav.reward_terms(state.position_w, state.velocity_w, previous, env.arena.goal,
                                     d, env.z_band, env.smoothness_weight)
            assert reward == pytest.approx(sum(terms.values()))
            rows.append(obs)
            if terminated or truncated:
                break
        runs.append(np.array(rows))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert runs[0].shape[1] == 152 and info["seed"] == 7


def test_the_side_walls_are_in_the_training_rays():
    arena = make_arena("quadrotor", "sparse", 0)
    r_wg = nav.goal_frame(arena.start, arena.goal)
    d = training_rays(arena, np.array([21.0, 0.0, 1.5]), nav.ray_directions_g() @ r_wg.T)
    assert d.min() <= 1.1  # x = 22 is 1 m ahead, the goal frame within a few degrees of x
    assert d.max() <= nav.RAY_RANGE_M


@pytest.mark.slow
def test_the_goal_is_not_terminal_in_training_but_is_under_the_harness_rules():
    seed = clear_line_seed()
    env = NavRLEnv("sparse")
    obs, _ = env.reset(seed=seed)
    reached_at, done = None, False
    while not done:
        obs, _, terminated, truncated, info = env.step(toward_goal(obs))
        done = terminated or truncated
        if reached_at is None and env.reached:
            reached_at = env.steps
    assert reached_at is not None and env.steps > reached_at  # flew on past the goal
    assert truncated and not terminated and env.steps == MAX_STEPS
    assert info["is_success"]

    env = NavRLEnv("sparse", training=False)
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(toward_goal(obs))
        done = terminated or truncated
    assert terminated and info["outcome"] == "success" and info["is_success"]
    assert env.steps <= reached_at + 1


def test_the_ray_rule_ends_a_trial_in_training():
    env = NavRLEnv("dense")
    env.reset(seed=3)
    done, outcome = False, None
    while not done:  # straight ahead at 2 m/s: into some cylinder, or out of the arena
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.5, 0.5]))
        done, outcome = terminated or truncated, info["outcome"]
    assert terminated and outcome in ("ray_collision", "collision", "out_of_bounds")
    assert not info["is_success"]
