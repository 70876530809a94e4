"""NavRL's network: its size, the released checkpoint's layout mapped 1:1, bad files, and
the ONNX export."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pilot.baselines.navrl.network import NAVRL_KEYS, NavRLNetwork, export_onnx, load_network
from pilot.errors import CheckpointError

#: the released ``checkpoint_13000``'s entries (docs/baselines.md)
RELEASED_PARAMETERS = 177_388


def released_layout(network: NavRLNetwork) -> dict[str, torch.Tensor]:
    """A synthetic checkpoint in the released NavRL layout, holding ``network``'s weights:
    every key under its upstream name, plus the value-norm and GAE entries."""
    ours_to_theirs = {v: k for k, v in NAVRL_KEYS.items()}
    state = {}
    for key, tensor in network.state_dict().items():
        prefix = next(p for p in ours_to_theirs if key.startswith(p))
        state[ours_to_theirs[prefix] + key[len(prefix):]] = tensor.clone()
    state.update({"value_norm.running_mean": torch.zeros(1),
                  "value_norm.running_mean_sq": torch.ones(1),
                  "value_norm.debiasing_term": torch.ones(1),
                  "gae.gamma": torch.tensor(0.99), "gae.lmbda": torch.tensor(0.95)})
    return state


@pytest.fixture(scope="module")
def network():
    torch.manual_seed(3)
    net = NavRLNetwork()
    with torch.no_grad():  # non-trivial heads, so that the mapping shows in the output
        for p in net.parameters():
            p.add_(0.05 * torch.randn_like(p))
    return net.eval()


def test_the_size_matches_the_released_checkpoint(network):
    state = released_layout(network)
    assert sum(t.numel() for t in state.values()) == RELEASED_PARAMETERS
    assert "feature_extractor.module.0.module.7.weight" in state  # Linear 288 → 128
    assert state["feature_extractor.module.0.module.7.weight"].shape == (128, 288)
    assert state["feature_extractor.module.3.module.0.weight"].shape == (256, 200)
    assert state["actor.module.0.module.alpha_layer.weight"].shape == (3, 256)
    assert state["critic.module.weight"].shape == (1, 256)


def test_a_released_layout_checkpoint_loads_to_the_same_policy(network, tmp_path):
    path = tmp_path / "navrl_checkpoint.pt"
    torch.save(released_layout(network), path)
    loaded = load_network(path)
    x = torch.rand(5, 152) * 4
    with torch.no_grad():
        torch.testing.assert_close(loaded(x), network(x))
        torch.testing.assert_close(loaded.value(x), network.value(x))
    a = network(x).detach()
    assert torch.all((a > 0) & (a < 1))


def test_bad_checkpoints_are_one_clear_error(network, tmp_path):
    state = released_layout(network)
    state["actor.module.0.module.gamma_layer.weight"] = torch.zeros(3, 256)
    torch.save(state, tmp_path / "extra.pt")
    with pytest.raises(CheckpointError, match="unexpected key"):
        load_network(tmp_path / "extra.pt")
    state = released_layout(network)
    state["critic.module.weight"] = torch.zeros(1, 128)
    torch.save(state, tmp_path / "shape.pt")
    with pytest.raises(CheckpointError, match="shape"):
        load_network(tmp_path / "shape.pt")
    (tmp_path / "torn.pt").write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(CheckpointError, match="cannot read"):
        load_network(tmp_path / "torn.pt")
    with pytest.raises(CheckpointError, match="does not exist"):
        load_network(tmp_path / "missing.safetensors")


def test_the_onnx_export_matches_torch(network, tmp_path):
    import onnxruntime as ort

    path = export_onnx(network, tmp_path / "navrl.onnx")
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    x = (np.random.default_rng(0).random((4, 152)) * 4).astype(np.float32)
    with torch.no_grad():
        expected = network(torch.from_numpy(x)).numpy()
    np.testing.assert_allclose(session.run(None, {"observation": x})[0], expected, atol=1e-5)
