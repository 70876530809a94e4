"""An environment checker in the spirit of Stable-Baselines3's ``check_env``."""

from __future__ import annotations

import numpy as np

from pilot.sim.env import OBSERVATION_KEYS, PilotEnv

#: names that would mean privileged state has leaked into the student's observation
PRIVILEGED_WORDS = ("arena", "obstacle", "sdf", "clearance", "surface", "map", "privileged")


def check_env(env: PilotEnv, seed: int = 0, steps: int = 3) -> None:
    """Raise AssertionError (with the reason) if ``env`` breaks the contract:

    spaces hold what reset and step return; ``reset(seed)`` replays exactly (observations,
    rewards); the physics rate is a multiple of the planning rate; the observation holds
    only sensor fields.
    """
    assert env.physics_hz % env.planning_hz == 0, (
        f"physics rate {env.physics_hz} Hz is not divisible by planning {env.planning_hz} Hz")
    keys = set(env.observation_space.spaces)
    assert keys == set(OBSERVATION_KEYS), f"observation keys {sorted(keys)}"
    leaked = [k for k in keys if any(word in k.lower() for word in PRIVILEGED_WORDS)]
    assert not leaked, f"privileged field(s) in the observation: {leaked}"

    def rollout():
        obs, _ = env.reset(seed=seed)
        assert env.observation_space.contains(obs), "reset() observation outside its space"
        trace = [obs]
        hover = np.zeros(env.action_space.shape, dtype=np.float32)
        for _ in range(steps):
            obs, reward, terminated, truncated, _ = env.step(hover)
            assert env.observation_space.contains(obs), "step() observation outside its space"
            assert isinstance(reward, float) and np.isfinite(reward), f"reward {reward!r}"
            trace.append((obs, reward))
            if terminated or truncated:
                break
        return trace

    first, second = rollout(), rollout()
    assert len(first) == len(second), "reset(seed) does not replay: episode lengths differ"
    for a, b in zip(first, second, strict=True):
        obs_a, obs_b = (a[0], b[0]) if isinstance(a, tuple) else (a, b)
        for key in OBSERVATION_KEYS:
            assert np.array_equal(obs_a[key], obs_b[key]), f"reset(seed) does not replay {key}"
        if isinstance(a, tuple):
            assert a[1] == b[1], "reset(seed) does not replay the rewards"
    assert env.action_space.contains(np.zeros(env.action_space.shape, np.float32))
