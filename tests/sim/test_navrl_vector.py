"""The batched NavRL training scenes against the single env they re-implement: Gymnasium's
``SyncVectorEnv`` of ``NavRLEnv`` (SAME_STEP autoreset) and ``NavRLVectorEnv`` fed the same
seeds and actions give the same observations, rewards, terminations, truncations and infos;
a seed replays; bad input is one error."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from pilot.errors import ConfigError
from pilot.sim.navrl_env import NavRLEnv
from pilot.sim.navrl_vector import NavRLVectorEnv

SCENES = 4
MAX_STEPS = 60  # short episodes, so that truncations happen beside the other endings


def actions(rng: np.random.Generator, t: int) -> np.ndarray:
    """Uniform actions pushed forward, every other step full speed diagonally: fast enough
    to end episodes by every rule (an exact collision needs > 0.15 m in one decision)."""
    a = rng.random((SCENES, 3))
    a[:, 0] = np.maximum(a[:, 0], 0.7)
    if t % 2:
        a[:] = 1.0, 1.0, 0.5
    return a


def run(env, seed: int, steps: int) -> list[tuple]:
    rng = np.random.default_rng(seed)
    rows = [env.reset(seed=seed)]
    rows += [env.step(actions(rng, t)) for t in range(steps)]
    return rows


def test_the_batch_flies_what_the_single_env_flies():
    single = SyncVectorEnv([lambda: NavRLEnv(max_steps=MAX_STEPS) for _ in range(SCENES)],
                           autoreset_mode=AutoresetMode.SAME_STEP)
    batch = NavRLVectorEnv(SCENES, max_steps=MAX_STEPS)
    expected, got = run(single, 3, 200), run(batch, 3, 200)
    np.testing.assert_array_equal(expected[0][1]["seed"], got[0][1]["seed"])
    np.testing.assert_allclose(expected[0][0], got[0][0], atol=1e-6)
    outcomes = set()
    for (obs_e, rew_e, term_e, trunc_e, info_e), (obs_g, rew_g, term_g, trunc_g, info_g) in \
            zip(expected[1:], got[1:], strict=True):
        np.testing.assert_allclose(obs_e, obs_g, atol=1e-6)
        np.testing.assert_allclose(rew_e, rew_g, rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(term_e, term_g)
        np.testing.assert_array_equal(trunc_e, trunc_g)
        assert set(info_e) == set(info_g)
        ended = term_e | trunc_e
        if not ended.all():
            np.testing.assert_array_equal(info_e["_outcome"], info_g["_outcome"])
            assert list(info_e["outcome"]) == list(info_g["outcome"])
        if not ended.any():
            continue
        final_e, final_g = info_e["final_info"], info_g["final_info"]
        assert list(final_e["outcome"]) == list(final_g["outcome"])
        np.testing.assert_array_equal(final_e["is_success"], final_g["is_success"])
        np.testing.assert_array_equal(info_e["seed"], info_g["seed"])
        for b in np.flatnonzero(ended):
            np.testing.assert_allclose(info_e["final_obs"][b], info_g["final_obs"][b],
                                       atol=1e-6)
            outcomes.add(final_e["outcome"][b])
    # None: truncated at MAX_STEPS
    assert outcomes == {"collision", "ray_collision", "out_of_bounds", None}


def test_a_seed_replays_and_the_infos_follow_gymnasium():
    first, second = (run(NavRLVectorEnv(SCENES, max_steps=MAX_STEPS), 11, 60) for _ in "ab")
    for a, b in zip(first[1:], second[1:], strict=True):
        for x, y in zip(a[:4], b[:4], strict=True):
            np.testing.assert_array_equal(x, y)
    obs, rewards, terminated, truncated, _ = first[-1]
    assert obs.shape == (SCENES, 152) and obs.dtype == np.float32
    assert rewards.shape == terminated.shape == truncated.shape == (SCENES,)
    assert not np.any(terminated & truncated)


def test_bad_input_is_one_error():
    with pytest.raises(ConfigError, match="num_envs"):
        NavRLVectorEnv(0)
    with pytest.raises(ConfigError, match="unknown"):
        NavRLVectorEnv(2, arena="nowhere")
    env = NavRLVectorEnv(2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 3)))
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=r"float\[2, 3\]"):
        env.step(np.zeros(3))
    with pytest.raises(ConfigError, match="scene 1's action is not finite"):
        env.step(np.array([[0.5, 0.5, 0.5], [np.nan, 0.5, 0.5]]))
    with pytest.raises(ConfigError, match="3 seeds for 2 scenes"):
        env.reset(seed=[1, 2, 3])
