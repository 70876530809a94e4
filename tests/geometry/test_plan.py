"""PlanSpec: one plan shape for the episode, the expert and the student."""

from __future__ import annotations

import numpy as np
import pytest

from pilot.errors import ConfigError
from pilot.expert.config import MPCExpertConfig
from pilot.geometry.plan import DEFAULT_PLAN, PlanSpec
from pilot.policy.config import PolicyConfig
from pilot.sim.episode import EpisodeConfig


def test_the_three_configs_share_one_plan():
    assert EpisodeConfig().plan == PolicyConfig().plan == DEFAULT_PLAN
    assert PlanSpec.of(MPCExpertConfig()) == DEFAULT_PLAN
    shorter = EpisodeConfig(segments=2, segment_duration_s=0.25).plan
    assert (shorter.segments, shorter.horizon_s) == (2, 0.5)
    assert shorter.basis(2).shape == (2, 6, 2)


def test_sample_times_span_the_horizon():
    times = DEFAULT_PLAN.sample_times()
    assert times.shape == (15,) and times[0] > 0
    np.testing.assert_allclose(times[-1], DEFAULT_PLAN.horizon_s)


@pytest.mark.parametrize(("field", "value"), [("segments", 0), ("degree", 1),
                                              ("segment_duration_s", 0.0),
                                              ("horizon_samples", True)])
def test_a_bad_plan_is_one_line_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        PlanSpec(**{field: value})
    if field != "horizon_samples":  # the episode has no H
        with pytest.raises(ConfigError, match=f"EpisodeConfig.{field}"):
            EpisodeConfig(**{field: value})
    with pytest.raises(ConfigError, match=f"PolicyConfig.{field}|{field}"):
        PolicyConfig(**{field: value})


def test_a_checkpoint_config_with_the_flat_fields_loads():
    stored = {**PolicyConfig().to_dict(), "segments": 2, "degree": 4}
    assert PolicyConfig.from_dict(stored).plan == PlanSpec(segments=2, degree=4)
