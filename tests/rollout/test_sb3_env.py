"""The batched NavRL scenes under SB3: its own ``DummyVecEnv`` of the single env and
:class:`~pilot.rollout.sb3_env.SB3VectorEnv` give SB3 the same steps."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

from pilot.rollout.sb3_env import SB3VectorEnv
from pilot.sim.navrl_env import NavRLEnv
from pilot.sim.navrl_vector import NavRLVectorEnv


def test_sb3_sees_the_batched_scenes_as_its_own_vector_of_single_envs():
    reference = DummyVecEnv([lambda: NavRLEnv(max_steps=20) for _ in range(3)])
    batch = SB3VectorEnv(NavRLVectorEnv(3, max_steps=20))
    for vec in (reference, batch):
        vec.seed(5)
    np.testing.assert_allclose(reference.reset(), batch.reset(), atol=1e-6)
    rng, ended = np.random.default_rng(0), 0
    for _ in range(60):
        action = rng.random((3, 3)).astype(np.float32)
        (obs_r, rew_r, done_r, info_r), (obs_b, rew_b, done_b, info_b) = (
            vec.step(action) for vec in (reference, batch))
        np.testing.assert_allclose(obs_r, obs_b, atol=1e-6)
        np.testing.assert_allclose(rew_r, rew_b, rtol=1e-6)
        np.testing.assert_array_equal(done_r, done_b)
        for r, b in zip(info_r, info_b, strict=True):
            assert r["TimeLimit.truncated"] == b["TimeLimit.truncated"]
            assert ("terminal_observation" in r) == ("terminal_observation" in b)
            if "terminal_observation" in r:
                np.testing.assert_allclose(r["terminal_observation"],
                                           b["terminal_observation"], atol=1e-6)
                assert r["is_success"] == b["is_success"]
                ended += 1
    assert ended >= 3
