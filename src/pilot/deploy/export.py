"""``pilot export``: the student as one streaming ONNX graph (needs torch; see
:mod:`pilot.deploy.runtime` for the runtime's inputs, outputs and units).

Graph inputs (schema 2): ``depth_m`` float[1, 1, H, W] (m), ``velocity_h`` float[1, 3]
(m/s), ``goal_h`` float[1, 3] (m), ``features_in`` float[S, D] (the previous k − 1 encoder
features with their velocities, oldest first; S = max(k − 1, 1)), ``first`` bool[1, 1]
(true on a flight's first step); outputs: the network output float[1, *output_shape] and
``features_out`` float[S, D]. Normalisation is inside (folded into the weights). The ONNX
metadata records the format, the schema version, the policy config (JSON) and the SHA-256
of the weights.
"""

from __future__ import annotations

import copy
import hashlib
import json
import warnings
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn

from pilot.deploy.runtime import ONNX_FORMAT, ONNX_SCHEMA_VERSION
from pilot.policy.checkpoint import SHIPPED, load_checkpoint
from pilot.policy.model import DILATIONS, PilotPolicy, goal_feature

OPSET = 17


def last_output_taps(history: int, kernel: int, dilations) -> list[tuple[list[int], list[int]]]:
    """Which outputs of each causal TCN layer the newest step's output needs.

    Returns, per layer (first to last), its output times to compute and the flat list of
    their kernel taps' input times (``kernel`` per output, oldest first; −1: the causal
    zero padding). Window times run 0..history − 1; the last layer computes only the newest.
    """
    needed = [history - 1]
    layers = []
    for d in reversed(tuple(dilations)):
        taps = [max(t - (kernel - 1 - j) * d, -1) for t in needed for j in range(kernel)]
        layers.append((needed, taps))
        needed = sorted({t for t in taps if t >= 0})
    return layers[::-1]


def folded(model: PilotPolicy) -> PilotPolicy:
    """A copy with the normalisation folded into the weights (the same function up to
    rounding): depth / max range into the stem, velocity / max speed into the first layer
    that reads it, and the target mean and std into the last linear layer."""
    model = copy.deepcopy(model).eval()
    c = model.config
    with torch.no_grad():
        model.encoder[0].weight /= c.max_depth_m
        readers = [model.tcn.layers[0].conv, model.tcn.project] if model.tcn else [model.mlp[0]]
        D = model.feature_dim
        for layer in readers:
            layer.weight[:, D - 3:D] /= c.max_speed_mps
        last = model.mlp[-1]
        std, mean = model.target_std.reshape(-1), model.target_mean.reshape(-1)
        last.weight *= std[:, None]
        last.bias.copy_(std * last.bias + mean)
    return model


class StreamingStep(nn.Module):
    """One streaming step of a :class:`PilotPolicy`, its feature buffer explicit state
    (the same function as :meth:`StudentPlanner.step`, to rounding), lean for onnxruntime:
    normalisation folded into the weights (:func:`folded`), features kept as rows (time
    major) so that every TCN layer is one gather of its taps' rows and one matrix product,
    and the TCN evaluated only where the newest output needs it
    (:func:`last_output_taps`: 5 + 3 + 1 of its 3 × 10 outputs for k = 10).

    Inputs: depth float[1, 1, H, W] (m), velocity float[1, 3] (m/s), goal float[1, 3] (m),
    features_in float[S, D], first bool[1, 1]; outputs: the network output
    float[1, *output_shape] and features_out float[S, D] (S = max(k − 1, 1)).
    """

    def __init__(self, model: PilotPolicy) -> None:
        super().__init__()
        self.model = model = folded(model)
        c = model.config
        if model.tcn is None:
            return
        self.layers = last_output_taps(c.history, c.tcn_kernel, DILATIONS)
        self.register_buffer("zero_in", torch.zeros(1, model.feature_dim))
        self.register_buffer("zero", torch.zeros(1, c.tcn_channels))
        # row 0 of layer 0's input is always the zero padding; a later layer's input gets
        # one only where a tap needs it
        self.padded = [i == 0 or min(taps) < 0 for i, (_, taps) in enumerate(self.layers)]
        times_in = list(range(c.history))
        for i, ((times, taps), layer) in enumerate(zip(self.layers, model.tcn.layers,
                                                       strict=True)):
            index = [times_in.index(t) + self.padded[i] if t >= 0 else 0 for t in taps]
            self.register_buffer(f"taps{i}", torch.tensor(index))
            self.register_buffer(f"residual{i}",
                                 torch.tensor([times_in.index(t) + (i == 0) for t in times]))
            # conv weight [C_out, C_in, K] as a matrix over the taps' rows, oldest first
            self.register_buffer(f"weight{i}", layer.conv.weight.permute(0, 2, 1).flatten(1))
            times_in = times

    def forward(self, depth_m, velocity_h, goal_h, features_in, first):
        model, c = self.model, self.model.config
        feature = torch.cat([model.encoder(depth_m), velocity_h], dim=1)  # [1, D]
        goal = goal_feature(goal_h, c.goal_saturation_m)
        if model.tcn is None:
            y = model.mlp(torch.cat([feature, goal], dim=1))
            return y.reshape(1, *c.output_shape), feature  # no state: the graph drops it
        past = torch.where(first, feature, features_in)  # [k − 1, D]
        x = torch.cat([self.zero_in, past, feature])  # time t in row t + 1; row 0: padding
        h = x
        for i, (layer, (times, _)) in enumerate(zip(model.tcn.layers, self.layers,
                                                    strict=True)):
            source = torch.cat([self.zero, h]) if i > 0 and self.padded[i] else h
            gathered = source.index_select(0, getattr(self, f"taps{i}"))
            gathered = gathered.reshape(len(times), -1)  # [T, K · C_in]
            residual = h.index_select(0, getattr(self, f"residual{i}"))
            if i == 0:
                residual = F.linear(residual, model.tcn.project.weight[:, :, 0],
                                    model.tcn.project.bias)
            h = F.relu(F.linear(gathered, getattr(self, f"weight{i}"), layer.conv.bias)) \
                + residual
        y = model.mlp(torch.cat([h, goal], dim=1))
        return y.reshape(1, *c.output_shape), x[2:]


def weights_sha256(model: PilotPolicy) -> str:
    digest = hashlib.sha256()
    for name, tensor in sorted(model.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.detach().contiguous().numpy().tobytes())
    return digest.hexdigest()


def example_inputs(model: PilotPolicy) -> tuple[torch.Tensor, ...]:
    c = model.config
    D = model.feature_dim
    S = max(c.history - 1, 1)
    return (torch.full((1, 1, c.depth_height, c.depth_width), 3.0), torch.zeros(1, 3),
            torch.tensor([[10.0, 0.0, 0.0]]), torch.zeros(S, D),
            torch.ones(1, 1, dtype=torch.bool))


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
                       # its file name only: the same export, made anywhere, is the same bytes
                       "checkpoint": Path(checkpoint).name if checkpoint else "shipped"}.items():
        entry = graph.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(graph, str(out))
    return out
