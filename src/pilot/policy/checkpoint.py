"""Checkpoints: safetensors weights whose header carries the resolved policy config.

A checkpoint is one ``.safetensors`` file (weights and normalisation buffers); its metadata
holds ``format``, ``schema_version`` and ``policy_config`` (JSON), plus free-form
``training`` information. Training runs also keep ``train_state.pt`` (optimizer and RNG
state) beside it for ``--resume``; a planner needs only the ``.safetensors`` file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from pilot.errors import CheckpointError
from pilot.models import SHIPPED_CHECKPOINT
from pilot.policy.config import PolicyConfig
from pilot.policy.model import PilotPolicy
from pilot.validation import check_format

FORMAT = "pilot-policy"
SCHEMA_VERSION = 1
#: the shipped model's checkpoint (``pilot.planners.make("pilot", backend="torch")``)
SHIPPED = SHIPPED_CHECKPOINT


def save_checkpoint(model: PilotPolicy, path: str | Path,
                    training: dict[str, Any] | None = None) -> Path:
    """Write ``model`` atomically (a temporary file, then a rename)."""
    from safetensors.torch import save

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    metadata = {"format": FORMAT, "schema_version": str(SCHEMA_VERSION),
                "policy_config": json.dumps(model.config.to_dict(), sort_keys=True),
                "training": json.dumps(training or {}, sort_keys=True)}
    tensors = {k: v.detach().contiguous().clone() for k, v in model.state_dict().items()}
    tmp = path.with_suffix(".tmp")
    try:
        tmp.write_bytes(save(tensors, metadata=metadata))  # save_file would make it 0600
        os.replace(tmp, path)
    except (OSError, RuntimeError) as err:  # a full disk; safetensors may raise either
        tmp.unlink(missing_ok=True)
        why = getattr(err, "strerror", None) or " ".join(str(err).split())[:200]
        raise OSError(f"{path}: cannot write the checkpoint ({why})") from None
    return path


def read_metadata(path: str | Path) -> dict[str, str]:
    from safetensors import safe_open

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint")
    try:
        with safe_open(str(path), framework="pt") as f:
            metadata = f.metadata() or {}
    except Exception as err:  # safetensors raises its own error types
        raise CheckpointError(f"{path}: not a readable safetensors file ({err})") from None
    check_format(path, metadata, FORMAT, SCHEMA_VERSION, "pilot policy checkpoint",
                 CheckpointError)
    return metadata


def _policy_config(path: str | Path, metadata: dict[str, str]) -> PolicyConfig:
    try:
        return PolicyConfig.from_dict(json.loads(metadata["policy_config"]))
    except (KeyError, ValueError, TypeError) as err:
        raise CheckpointError(f"{path}: bad policy config in the checkpoint ({err})") from None


def read_policy_config(path: str | Path) -> PolicyConfig:
    """The policy config a checkpoint records, without building the model."""
    return _policy_config(path, read_metadata(path))


def load_checkpoint(path: str | Path, expect: dict[str, Any] | None = None
                    ) -> tuple[PilotPolicy, dict[str, Any]]:
    """The model (in eval mode) and its training information.

    ``expect``: policy-config fields the caller needs (e.g. ``{"variant": "pilot-a",
    "depth_height": 64}``); any difference raises :class:`CheckpointError` naming it.
    """
    from safetensors.torch import load_file

    metadata = read_metadata(path)
    config = _policy_config(path, metadata)
    for key, value in (expect or {}).items():
        if getattr(config, key) != value:
            raise CheckpointError(f"{path}: checkpoint has {key}={getattr(config, key)!r}, "
                                  f"expected {value!r}")
    model = PilotPolicy(config)
    try:
        tensors = load_file(str(path))
        model.load_state_dict(tensors)
    except (RuntimeError, OSError) as err:
        raise CheckpointError(f"{path}: weights do not fit the config ({err})") from None
    bad = sorted(name for name, t in tensors.items()
                 if t.is_floating_point() and not bool(t.isfinite().all()))
    if bad:
        raise CheckpointError(f"{path}: non-finite weights in {len(bad)} tensor(s), e.g. "
                              f"{bad[0]} (a diverged training run?)")
    return model.eval(), json.loads(metadata.get("training", "{}"))
