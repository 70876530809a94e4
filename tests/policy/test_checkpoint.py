"""Checkpoint averaging: the mean of the weights, one config only."""

from __future__ import annotations

import pytest
import torch

from pilot.errors import CheckpointError
from pilot.policy.checkpoint import average_checkpoints, load_checkpoint, save_checkpoint
from pilot.policy.config import PolicyConfig
from pilot.policy.model import PilotPolicy

TINY = {"encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}


def _saved(tmp_path, name: str, seed: int, **fields) -> str:
    torch.manual_seed(seed)
    model = PilotPolicy(PolicyConfig.from_variant("pilot", **{**TINY, **fields}))
    model.set_target_statistics(torch.randn(3, 6, 3).numpy(), torch.rand(3, 6, 3).numpy() + 0.5)
    for module in model.modules():  # BatchNorm statistics as after training
        if isinstance(module, torch.nn.BatchNorm2d):
            module.running_mean.normal_()
            module.running_var.uniform_(0.5, 2.0)
            module.num_batches_tracked.fill_(seed + 1)
    return str(save_checkpoint(model, tmp_path / f"{name}.safetensors"))


def test_the_average_is_the_mean_of_every_float_tensor_and_keeps_the_counters(tmp_path):
    paths = [_saved(tmp_path, name, seed) for name, seed in (("a", 0), ("b", 1), ("c", 2))]
    out = average_checkpoints(paths, tmp_path / "soup.safetensors")
    states = [load_checkpoint(p)[0].state_dict() for p in paths]
    soup, training = load_checkpoint(out)
    assert training == {"average_of": paths}
    for name, tensor in soup.state_dict().items():
        if tensor.is_floating_point():
            expected = sum(state[name].double() for state in states) / 3
            torch.testing.assert_close(tensor.double(), expected, rtol=0, atol=1e-6)
        else:  # BatchNorm step counters: the first checkpoint's
            assert torch.equal(tensor, states[0][name])
    assert any(not torch.equal(states[0][n], states[1][n]) for n in states[0])


def test_a_checkpoint_averaged_with_itself_flies_the_same_plans(tmp_path):
    path = _saved(tmp_path, "a", 0)
    out = average_checkpoints([path, path], tmp_path / "soup.safetensors")
    model, soup = load_checkpoint(path)[0], load_checkpoint(out)[0]
    depth = torch.rand(2, model.config.history, 64, 112) * 7
    velocity, goal = torch.randn(2, model.config.history, 3), torch.randn(2, 3) * 10
    torch.testing.assert_close(soup(depth, velocity, goal), model(depth, velocity, goal),
                               rtol=0, atol=1e-6)


def test_checkpoints_of_other_configs_or_none_cannot_be_averaged(tmp_path):
    a, b = _saved(tmp_path, "a", 0), _saved(tmp_path, "b", 1, mlp_hidden=16)
    with pytest.raises(CheckpointError, match=r"b\.safetensors: its policy config differs"):
        average_checkpoints([a, b], tmp_path / "soup.safetensors")
    with pytest.raises(CheckpointError, match="no checkpoints"):
        average_checkpoints([], tmp_path / "soup.safetensors")
    assert not (tmp_path / "soup.safetensors").exists()
