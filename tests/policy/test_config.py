"""TrainConfig's typed nested parts: PolicyOverrides and LossWeights."""

from __future__ import annotations

import pytest

from pilot.errors import ConfigError
from pilot.policy.config import LossWeights, PolicyOverrides, TrainConfig


def test_a_config_file_shape_builds_typed_parts_and_round_trips():
    config = TrainConfig(policy={"variant": "pilot-s", "goal_saturation_m": 18},
                         loss={"obstacle": 2.0})
    assert isinstance(config.policy, PolicyOverrides) and isinstance(config.loss, LossWeights)
    assert config.policy.goal_saturation_m == 18.0 and config.policy.history is None
    assert config.loss == LossWeights(obstacle=2.0)
    d = config.to_dict()
    assert d["policy"] == {"variant": "pilot-s", "goal_saturation_m": 18.0}
    assert d["loss"] == {"lower": 0.1, "upper": 0.1, "continuity": 0.1, "obstacle": 2.0}
    assert TrainConfig.from_dict(d) == config
    assert config.policy_config("fixedwing").plan_dim == 2  # the platform's, not overridden


def test_an_old_run_config_still_reads():
    """A run saved before the typed parts (policy and loss as given, the removed opening
    head's fields at their neutral values) reads as the same config."""
    old = {"dataset": "d.zarr", "policy": {"variant": "pilot", "encoder_columns": 1,
                                           "opening_head": False},
           "loss": {"lower": 0.1, "opening": 1.0}, "opening_targets": None}
    assert TrainConfig.from_dict(old) == TrainConfig(dataset="d.zarr")
    with pytest.raises(ConfigError, match="opening_head=True is a removed experiment"):
        TrainConfig.from_dict({**old, "policy": {"opening_head": True}})


@pytest.mark.parametrize(("part", "value", "message"), [
    ("policy", {"encoder_widht": 3}, "policy has no option 'encoder_widht'"),
    ("policy", {"history": "ten"}, "policy option 'history' wants an integer"),
    ("policy", {"variant": "pilot-x"}, "unknown variant"),
    ("policy", {"variant": "pilot-s", "history": 4}, "history must be 1"),
    ("loss", {"upper": -0.5}, "loss.upper must be ≥ 0"),
    ("loss", {"opening": 1.0}, "loss has no option 'opening'"),
])
def test_bad_nested_entries_are_refused_on_creation(part, value, message):
    with pytest.raises(ConfigError, match=message):
        TrainConfig(**{part: value})
