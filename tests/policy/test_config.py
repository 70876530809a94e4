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
    ("loss", {"upper": -0.5}, "loss.upper=-0.5 is outside its domain 0 ≤ x"),
    ("loss", {"obstacle": float("nan")}, "loss.obstacle=nan is outside its domain"),
    ("loss", {"lower": "high"}, "field 'loss.lower' must be a number"),
    ("policy", {"history": 0}, "policy.history=0 is outside its domain 1 ≤ x ≤ 15"),
    ("policy", {"history": "16"}, "policy option history=16 is outside its domain"),
    ("loss", {"opening": 1.0}, "loss has no option 'opening'"),
])
def test_bad_nested_entries_are_refused_on_creation(part, value, message):
    with pytest.raises(ConfigError, match=message):
        TrainConfig(**{part: value})


@pytest.mark.parametrize(("value", "message"), [
    ({"threads": -1}, "TrainConfig.threads=-1 is outside its domain 0 ≤ x ≤ 1024"),
    ({"workers": 2000}, "TrainConfig.workers=2000 is outside its domain"),
    ({"epochs": 0}, "TrainConfig.epochs=0 is outside its domain 1 ≤ x"),
    ({"batch_size": 4, "window": 4}, "TrainConfig.batch_size=4 is outside its domain 8 ≤ x"),
    ({"learning_rate": 0.0}, "TrainConfig.learning_rate=0.0 is outside its domain 0 < x ≤ 1"),
    ({"learning_rate": float("inf")}, "TrainConfig.learning_rate=inf is outside"),
    ({"validation_fraction": 1.0}, "validation_fraction=1.0 is outside its domain 0 ≤ x < 1"),
    ({"seed": -1}, "TrainConfig.seed=-1 is outside its domain"),
    ({"threads": "2"}, "threads must be a non-negative integer, got '2'"),
    ({"learning_rate": "fast"}, "field 'learning_rate' must be a number"),
])
def test_a_number_outside_its_domain_is_refused_on_creation(value, message):
    """A training config's numbers are checked when it is read, not when torch meets them
    (``threads: -1`` once failed in torch, after DAgger's round 0 was written)."""
    with pytest.raises(ConfigError, match=message):
        TrainConfig.from_dict(value)
