"""The Beta policy under Stable-Baselines3: the distribution against torch's own, the
weights copied into the shipped layout, and PPO improving a toy task within seconds."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from pilot.baselines.navrl.ppo import BetaDistribution, NavRLPolicy, network_from_policy


def test_the_beta_distribution_is_an_independent_beta():
    alpha, beta = torch.tensor([[2.0, 3.0, 1.5]]), torch.tensor([[4.0, 1.2, 1.5]])
    dist = BetaDistribution(3).proba_distribution((alpha, beta))
    a = torch.tensor([[0.2, 0.9, 0.5]])
    expected = torch.distributions.Beta(alpha, beta).log_prob(a).sum(-1)
    torch.testing.assert_close(dist.log_prob(a), expected)
    torch.testing.assert_close(dist.mode(), alpha / (alpha + beta))
    torch.testing.assert_close(dist.get_actions(deterministic=True), alpha / (alpha + beta))
    assert torch.isfinite(dist.log_prob(torch.tensor([[0.0, 1.0, 1.0]]))).all()  # clamped


class Toy(gym.Env):
    """Eight steps a trial; the observation's first number s = ±1 says which action
    earns the most: reward 1 − |a₀ − (0.5 + 0.4 s)|."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (152,), np.float32)
    action_space = gym.spaces.Box(0.0, 1.0, (3,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def _obs(self):
        self.sign = float(self.np_random.choice([-1.0, 1.0]))
        obs = np.zeros(152, np.float32)
        obs[0] = self.sign
        return obs

    def step(self, action):
        reward = 1.0 - abs(float(action[0]) - (0.5 + 0.4 * self.sign))
        self.t += 1
        return self._obs(), reward, False, self.t >= 8, {}


def mean_reward(model: PPO, trials: int = 64) -> float:
    env, total = Toy(), 0.0
    obs, _ = env.reset(seed=123)
    for _ in range(trials):
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, _, truncated, _ = env.step(action)
        total += reward
        if truncated:
            obs, _ = env.reset()
    return total / trials


@pytest.fixture(scope="module")
def trained():
    torch.set_num_threads(1)
    model = PPO(NavRLPolicy, DummyVecEnv([Toy] * 4), n_steps=64, batch_size=64, n_epochs=4,
                learning_rate=3e-3, gamma=0.5, seed=0, device="cpu")
    before = mean_reward(model)
    model.learn(4096)
    return model, before


@pytest.mark.slow
def test_ppo_improves_the_return_of_a_toy_task(trained):
    model, before = trained
    after = mean_reward(model)
    assert before == pytest.approx(0.6, abs=0.05)  # the untrained mean ≈ 0.5: |0.5 − 0.9|
    assert after > before + 0.2, (before, after)


@pytest.mark.slow
def test_the_shipped_layout_holds_the_policy(trained):
    model, _ = trained
    network = network_from_policy(model.policy)
    obs = np.zeros((2, 152), np.float32)
    obs[:, 0] = [-1.0, 1.0]
    expected, _ = model.predict(obs, deterministic=True)
    with torch.no_grad():
        np.testing.assert_allclose(network(torch.from_numpy(obs)).numpy(), expected,
                                   atol=1e-6)
