"""``pilot train-rl``'s settings (fast: no training): the declared domains and the type
checks of :class:`~pilot.rollout.train_rl.RLConfig`."""

from __future__ import annotations

import pytest

from pilot.errors import ConfigError
from pilot.rollout.train_rl import RLConfig


def test_the_defaults_and_the_shipped_settings_build():
    RLConfig(out="o")
    RLConfig(out="o", total_steps=1_000_000, seed=0, envs=8, eval_every_steps=100_000,
             eval_episodes=20)


@pytest.mark.parametrize(("name", "value"), [
    ("envs", 0), ("total_steps", 10**12), ("seed", -1), ("seed", 2**32), ("batch_size", 1),
    ("gamma", 1.5), ("learning_rate", 0.0), ("ent_coef", -0.1), ("n_steps", 10**7)])
def test_a_value_outside_its_domain_is_one_error(name, value):
    with pytest.raises(ConfigError, match=rf"RLConfig\.{name}=.* is outside its domain"):
        RLConfig(out="o", **{name: value})


def test_a_count_must_be_an_integer():
    with pytest.raises(ConfigError, match="envs must be an integer"):
        RLConfig(out="o", envs=2.0)
    with pytest.raises(ConfigError, match="epochs must be an integer"):
        RLConfig(out="o", epochs=True)
