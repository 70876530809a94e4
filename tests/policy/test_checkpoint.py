"""Checkpoints of removed experiments' fields: neutral values load, others are refused."""

from __future__ import annotations

import json

import pytest
import torch

from pilot.errors import CheckpointError
from pilot.models import SHIPPED, shipped_files
from pilot.policy.checkpoint import load_checkpoint, read_metadata, save_checkpoint
from pilot.policy.config import RETIRED, PolicyConfig
from pilot.policy.model import PilotPolicy

TINY = {"encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}


def _rewrite_config(path, **fields) -> None:
    """Re-save ``path`` with ``fields`` added to the policy config in its header."""
    from safetensors.torch import load_file, save_file

    metadata = read_metadata(path)
    config = {**json.loads(metadata["policy_config"]), **fields}
    save_file(load_file(str(path)), str(path),
              metadata={**metadata, "policy_config": json.dumps(config)})


@pytest.mark.parametrize("key", sorted(SHIPPED))
def test_no_shipped_checkpoint_uses_a_removed_experiment(key):
    """Every shipped model's config holds the retired fields at their neutral values (or
    not at all), so the shipped files load as they are."""
    path = shipped_files(key[1], key[0])["safetensors"]
    stored = json.loads(read_metadata(path)["policy_config"])
    for name, neutral in RETIRED["policy"].items():
        assert stored.get(name, neutral) == neutral, name
    model, _ = load_checkpoint(path)
    assert model.config.platform == key[0]


def test_a_checkpoint_with_retired_fields_loads_at_the_neutral_value_only(tmp_path):
    torch.manual_seed(0)
    model = PilotPolicy(PolicyConfig.from_variant("pilot", **TINY))
    path = save_checkpoint(model, tmp_path / "m.safetensors")
    _rewrite_config(path, encoder_columns=1, opening_head=False)
    loaded, _ = load_checkpoint(path)
    assert loaded.config == model.config
    _rewrite_config(path, encoder_columns=7)
    with pytest.raises(CheckpointError, match=r"encoder_columns=7 is a removed experiment"):
        load_checkpoint(path)
