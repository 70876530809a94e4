"""``pilot export``: the student as one streaming ONNX graph (needs torch; see
:mod:`pilot.deploy.runtime` for the graph's inputs, outputs and units).

Graph inputs: ``depth_m`` float[1, H, W] (m), ``velocity_h`` float[1, 3], ``goal_h``
float[1, 3], ``features_in`` float[1, S, D] (the previous k − 1 encoder features with
their velocities; S = max(k − 1, 1)), ``first`` float[1] (1 on a flight's first step);
outputs: the network output float[1, *output_shape] and ``features_out`` float[1, S, D].
Normalisation is inside. The ONNX metadata records the format, the schema version, the
policy config (JSON) and the SHA-256 of the weights.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

import torch
from torch import nn

from pilot.deploy.runtime import ONNX_FORMAT, ONNX_SCHEMA_VERSION
from pilot.policy.checkpoint import SHIPPED, load_checkpoint
from pilot.policy.model import PilotPolicy

OPSET = 17


class StreamingStep(nn.Module):
    """One streaming step of a :class:`PilotPolicy` with its feature buffer as explicit
    state (the same computation as :meth:`StudentPlanner.step`)."""

    def __init__(self, model: PilotPolicy) -> None:
        super().__init__()
        self.model = model
        self.k = model.config.history

    def forward(self, depth_m, velocity_h, goal_h, features_in, first):
        feature = self.model.encode(depth_m, velocity_h)[:, None]  # [1, 1, D]
        if self.k == 1:
            return self.model.head(feature, goal_h), features_in
        past = torch.where(first.reshape(1, 1, 1) > 0.5,
                           feature.expand(-1, self.k - 1, -1), features_in)
        window = torch.cat([past, feature], dim=1)  # [1, k, D]
        return self.model.head(window, goal_h), window[:, 1:]


def weights_sha256(model: PilotPolicy) -> str:
    digest = hashlib.sha256()
    for name, tensor in sorted(model.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.detach().contiguous().numpy().tobytes())
    return digest.hexdigest()


def example_inputs(model: PilotPolicy) -> tuple[torch.Tensor, ...]:
    c = model.config
    D = 8 * c.encoder_width + 3
    S = max(c.history - 1, 1)
    return (torch.full((1, c.depth_height, c.depth_width), 3.0), torch.zeros(1, 3),
            torch.tensor([[10.0, 0.0, 0.0]]), torch.zeros(1, S, D), torch.ones(1))


def export_onnx(checkpoint: str | Path | None, out: str | Path) -> Path:
    """Export a checkpoint (the shipped model when None) to ``out``."""
    import onnx

    model, _ = load_checkpoint(checkpoint or SHIPPED)
    step = StreamingStep(model).eval()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tracer's notes on shape checks and slices
        torch.onnx.export(step, example_inputs(model), str(out), dynamo=False,
                          opset_version=OPSET,
                          input_names=["depth_m", "velocity_h", "goal_h", "features_in",
                                       "first"],
                          output_names=["output", "features_out"])
    graph = onnx.load(str(out))
    for key, value in {"format": ONNX_FORMAT, "schema_version": str(ONNX_SCHEMA_VERSION),
                       "policy_config": json.dumps(model.config.to_dict(), sort_keys=True),
                       "weights_sha256": weights_sha256(model),
                       "checkpoint": str(checkpoint or "shipped")}.items():
        entry = graph.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(graph, str(out))
    return out
