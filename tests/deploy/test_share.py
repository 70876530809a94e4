"""One copy of the weights: an export that reads them from its checkpoint."""

from __future__ import annotations

import shutil

import numpy as np
import onnx
import pytest
import torch
from safetensors import safe_open
from test_runtime import TINY, recorded_inputs  # tests/deploy (pytest prepends it)

from pilot.deploy import Runtime, RuntimeInputError
from pilot.deploy.export import export_onnx
from pilot.deploy.share import channel_scale, safetensors_index, share_weights
from pilot.errors import CheckpointError
from pilot.models import SHIPPED, SHIPPED_BASELINES, shipped_files
from pilot.policy.checkpoint import save_checkpoint
from pilot.policy.config import PolicyConfig
from pilot.policy.model import PilotPolicy


def _trained_like(variant: str) -> PilotPolicy:
    """A tiny model whose BatchNorm statistics are not the identity (so the exporter's fold
    rescales every convolution)."""
    torch.manual_seed(1)
    model = PilotPolicy(PolicyConfig.from_variant(variant, **TINY))
    with torch.no_grad():
        for module in model.modules():
            if isinstance(module, torch.nn.BatchNorm2d):
                module.running_mean.uniform_(-0.2, 0.2)
                module.running_var.uniform_(0.5, 2.0)
                module.weight.uniform_(0.5, 1.5)
    model.set_target_statistics(torch.rand(*model.config.output_shape),
                                0.5 + torch.rand(*model.config.output_shape))
    return model


@pytest.fixture(scope="module", params=["pilot", "pilot-s"])
def pair(request, tmp_path_factory):
    """(standalone export, shared export) of one checkpoint, the shared one beside it."""
    tmp = tmp_path_factory.mktemp("share")
    checkpoint = save_checkpoint(_trained_like(request.param), tmp / "m.safetensors")
    standalone = export_onnx(checkpoint, tmp / "standalone" / "m.onnx")
    shared = tmp / "m.onnx"
    shutil.copy(standalone, shared)
    stats = share_weights(shared)
    return standalone, shared, checkpoint, stats


def test_shared_export_flies_bit_for_bit_like_the_standalone(pair):
    standalone, shared, _, stats = pair
    assert stats["onnx_bytes"] == shared.stat().st_size < standalone.stat().st_size / 2
    assert stats["shared_bytes"] > 2 * stats["inline_bytes"]
    one, two = Runtime(standalone), Runtime(shared)
    for depth, velocity, goal in recorded_inputs(6):
        np.testing.assert_array_equal(one.step(depth, velocity, goal),
                                      two.step(depth, velocity, goal))


def test_every_reference_is_a_checkpoint_tensor_read_by_safetensors(pair):
    """The offsets and lengths written, cross-checked against safetensors' own reader."""
    _, shared, checkpoint, _ = pair
    graph = onnx.load(str(shared), load_external_data=False).graph
    data = checkpoint.read_bytes()
    with safe_open(str(checkpoint), framework="np") as f:
        tensors = {name: f.get_tensor(name) for name in f.keys()}
    external = [t for t in graph.initializer if t.data_location == onnx.TensorProto.EXTERNAL]
    assert len(external) > 10
    by_bytes = {t.tobytes(): t for t in tensors.values()}
    for proto in external:
        info = {e.key: e.value for e in proto.external_data}
        assert info["location"] == checkpoint.name
        chunk = data[int(info["offset"]):int(info["offset"]) + int(info["length"])]
        assert chunk in by_bytes and list(by_bytes[chunk].shape) == list(proto.dims)


def test_sharing_again_changes_nothing(pair):
    _, shared, _, stats = pair
    before = shared.read_bytes()
    assert share_weights(shared)["onnx_bytes"] == stats["onnx_bytes"]
    assert shared.read_bytes() == before


def test_a_shared_export_moved_alone_names_the_missing_file(pair, tmp_path):
    _, shared, _, _ = pair
    alone = tmp_path / "m.onnx"
    shutil.copy(shared, alone)
    with pytest.raises(RuntimeInputError, match=r"m\.safetensors.*must sit beside it"):
        Runtime(alone)


def test_bad_pairs_are_one_line_errors(pair, tmp_path):
    standalone, _, checkpoint, _ = pair
    with pytest.raises(CheckpointError, match="must sit beside"):
        share_weights(standalone, checkpoint)
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        share_weights(standalone)
    broken = tmp_path / "m.onnx"
    broken.write_bytes(b"not onnx")
    (tmp_path / "m.safetensors").write_bytes(checkpoint.read_bytes())
    with pytest.raises(CheckpointError, match="not a loadable ONNX model"):
        share_weights(broken)
    assert broken.read_bytes() == b"not onnx"  # nothing written over
    (tmp_path / "m.safetensors").write_bytes(checkpoint.read_bytes()[:100])
    with pytest.raises(CheckpointError, match="not a readable safetensors file"):
        safetensors_index(tmp_path / "m.safetensors")


def test_channel_scale_finds_an_exact_rescaling_and_refuses_another_function():
    rng = np.random.default_rng(3)
    raw = rng.normal(size=(8, 4, 3, 3)).astype(np.float32)
    raw[2, 0] = 0.0
    scale = rng.uniform(0.1, 3.0, 8).astype(np.float32)
    folded = raw * scale[:, None, None, None]
    found = channel_scale(raw, folded)
    assert found is not None
    np.testing.assert_array_equal(raw * found[:, None, None, None], folded)
    nudged = folded.copy()
    nudged[5, 1, 1, 1] = np.nextafter(nudged[5, 1, 1, 1], np.float32(np.inf)) * 1.001
    assert channel_scale(raw, nudged) is None


def test_the_shipped_models_keep_one_copy_of_their_weights_under_20_mb():
    """The size target: every shipped export reads its weights from its own
    checkpoint, and all shipped files together stay under 20 MB."""
    total = 0
    for platform, name in [*SHIPPED, *SHIPPED_BASELINES]:
        files = shipped_files(name, platform)
        graph = onnx.load(str(files["onnx"]), load_external_data=False).graph
        locations = {e.value for t in graph.initializer for e in t.external_data
                     if e.key == "location"}
        assert locations == {files["safetensors"].name}, files["onnx"]
        total += sum(path.stat().st_size for path in files.values())
    assert total < 20e6, f"{total / 1e6:.1f} MB"
