"""The student network: shapes of every variant, causality, windows, streaming."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pilot.policy.config import VARIANTS, PolicyConfig
from pilot.policy.model import TCN, PilotPolicy, goal_feature

TINY = {"encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}


def inputs(config: PolicyConfig, batch: int = 2, frames: int | None = None, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    k = frames or config.history
    depth = torch.rand(batch, k, config.depth_height, config.depth_width, generator=g) * 7
    velocity = torch.randn(batch, k, 3, generator=g)
    goal = torch.randn(batch, 3, generator=g) * 10
    return depth, velocity, goal


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_every_variant_has_its_documented_shapes(variant):
    config = PolicyConfig.from_variant(variant, **TINY)
    model = PilotPolicy(config).eval()
    out = model(*inputs(config))
    expected = (2, 15, 3) if variant == "pilot-a" else (2, 3, 6, 3)
    assert tuple(out.shape) == expected
    assert config.history == VARIANTS[variant]["history"]
    with pytest.raises(ValueError, match="frames"):
        model(*inputs(config, frames=config.history + 1))


def test_paper_preset_is_the_standard_resnet18():
    from torchvision.models import resnet18

    ours = PilotPolicy(PolicyConfig.from_variant("pilot", "paper")).encoder
    theirs = resnet18()
    count = lambda m: sum(p.numel() for p in m.parameters())  # noqa: E731
    # torchvision's, with a one-channel stem and without its classifier
    expected = count(theirs) - count(theirs.fc) - 64 * 2 * 7 * 7
    assert count(ours) == expected


def test_cpu_preset_keeps_the_last_stage_at_4x7_and_its_weights_in_a_core_l2():
    model = PilotPolicy(PolicyConfig.from_variant("pilot", "cpu")).eval()
    maps = model.encoder[:-2](torch.zeros(1, 1, 64, 112))  # before the pooling
    assert tuple(maps.shape) == (1, 64, 4, 7)  # output stride 16, 4 × 16 channels
    assert model.feature_dim == 64 + 3
    assert 4 * sum(p.numel() for p in model.parameters()) < 2_000_000  # bytes


def test_checkpoints_without_the_layout_fields_load_as_the_standard_layout():
    stored = PolicyConfig().to_dict()
    for name in ("encoder_last_multiplier", "encoder_output_stride"):
        del stored[name]  # as in a header written before the fields existed
    model = PilotPolicy(PolicyConfig.from_dict(stored)).eval()
    maps = model.encoder[:-2](torch.zeros(1, 1, 64, 112))
    assert tuple(maps.shape) == (1, 128, 2, 4)


def test_tcn_is_causal():
    torch.manual_seed(0)
    tcn = TCN(5, 8, 3).eval()
    x = torch.randn(1, 12, 5)
    y = tcn(x)
    changed = x.clone()
    changed[:, 7] += 10.0  # a "future" step for every output before it
    y2 = tcn(changed)
    assert torch.equal(y[:, :7], y2[:, :7])
    assert not torch.allclose(y[:, 7:], y2[:, 7:])


def test_receptive_field_covers_the_history():
    torch.manual_seed(0)
    tcn = TCN(2, 16, 3).eval()
    x = torch.randn(1, 15, 2)
    base = tcn(x)[:, -1]
    for t in range(15):  # every one of the last 15 steps reaches the newest output
        changed = x.clone()
        changed[:, t] += 1.0
        assert not torch.allclose(tcn(changed)[:, -1], base)


def test_windows_equal_per_step_forward():
    config = PolicyConfig.from_variant("pilot-h5", **TINY)
    model = PilotPolicy(config).eval()
    depth, velocity, _ = inputs(config, frames=5 + 3)
    goal = torch.randn(2, 4, 3)
    with torch.no_grad():
        windows = model.forward_windows(depth, velocity, goal)
        steps = torch.stack([model(depth[:, i:i + 5], velocity[:, i:i + 5], goal[:, i])
                             for i in range(4)], dim=1)
    torch.testing.assert_close(windows, steps, atol=1e-6, rtol=0)


def test_goal_feature_is_eq_14():
    far, near = torch.tensor([[3.0, 4.0, 0.0]]), torch.tensor([[0.3, 0.4, 0.0]])
    torch.testing.assert_close(goal_feature(far), torch.tensor([[0.6, 0.8, 0.0]]))
    torch.testing.assert_close(goal_feature(near), near)


def test_outputs_are_in_metres_through_the_target_statistics():
    config = PolicyConfig.from_variant("pilot", **TINY)
    model = PilotPolicy(config).eval()
    with torch.no_grad():
        base = model(*inputs(config))
        mean = torch.full(config.output_shape, 5.0)
        model.set_target_statistics(mean, torch.ones(config.output_shape))
        shifted = model(*inputs(config))
    torch.testing.assert_close(shifted - base, torch.full_like(base, 5.0))


def test_bad_config_values_are_named():
    with pytest.raises(ValueError, match="variant"):
        PolicyConfig(variant="pilot-x")
    with pytest.raises(ValueError, match="history must be 1"):
        PolicyConfig(temporal="none", history=10)
    with pytest.raises(ValueError, match="history=20 is outside its domain 1 ≤ x ≤ 15"):
        PolicyConfig(history=20)  # beyond the TCN's receptive field at any kernel ≥ 3
    with pytest.raises(ValueError, match="encoder_width=0 is outside its domain"):
        PolicyConfig(encoder_width=0)
    with pytest.raises(ValueError, match="encoder_width must be a positive integer"):
        PolicyConfig(encoder_width=16.0)
    with pytest.raises(ValueError, match="encoder_output_stride=8 is outside its domain"):
        PolicyConfig(encoder_output_stride=8)
    with pytest.raises(ValueError, match="encoder_output_stride must be 16 or 32"):
        PolicyConfig(encoder_output_stride=24)
    assert np.prod(PolicyConfig().output_shape) == 54


def test_goal_saturation_keeps_the_distance_within_the_plan_reach():
    far, mid = torch.tensor([[9.0, 0.0, 0.0]]), torch.tensor([[3.0, 0.0, 0.0]])
    torch.testing.assert_close(goal_feature(mid, 4.5), torch.tensor([[3 / 4.5, 0.0, 0.0]]))
    torch.testing.assert_close(goal_feature(far, 4.5), torch.tensor([[1.0, 0.0, 0.0]]))
