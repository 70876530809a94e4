"""One copy of a model's weights: an ONNX export that reads them from its checkpoint.

A shipped model is a ``.safetensors`` checkpoint (training, ``backend=torch``) and an
``.onnx`` export (onnxruntime) of the same weights, so each held them twice.
:func:`share_weights` rewrites the export so that its initializers come from the
checkpoint's bytes as ONNX external data (location: the checkpoint's file name, beside the
``.onnx``; offset and length: the tensor's place in the safetensors file):

- an initializer equal to a checkpoint tensor (same dtype, shape and bytes) becomes a
  reference to it;
- a convolution weight that is a checkpoint tensor rescaled per output channel (the
  exporter folds BatchNorm into the convolution: W_c · γ_c / √(σ²_c + ε)) becomes the
  reference times a per-channel float32 scale s_c (``Mul``; the stem's depth
  normalisation, a ``Div`` by ``max_depth_m``, first) — used only when f32(W_c · s_c)
  reproduces every folded weight bit for bit. onnxruntime folds these nodes back into
  constants when it loads the graph;
- every other initializer (the TCN's re-laid weights, the folded output layer, small
  tensors) stays in the ``.onnx``.

The rewritten file is kept only if onnxruntime gives bit-identical outputs for it and the
original on seeded random inputs; otherwise the original stays and the call raises. The
``.onnx`` then needs its checkpoint beside it (copy both; ``onnx.save(onnx.load(path),
other)`` writes a standalone copy). Needs ``onnx`` (``pilot-uav[train]``).

Run as ``python -m pilot.deploy.share MODEL.onnx …`` (the checkpoint: the same stem's
``.safetensors``).
"""

from __future__ import annotations

import json
import struct
import sys
from pathlib import Path
from typing import Any

import numpy as np

from pilot.errors import CheckpointError, MissingDependencyError

# safetensors dtype codes → numpy
_DTYPES = {"F64": np.float64, "F32": np.float32, "F16": np.float16, "I64": np.int64,
           "I32": np.int32, "I16": np.int16, "I8": np.int8, "U8": np.uint8, "BOOL": np.bool_}
_MIN_SHARED_BYTES = 64  # smaller tensors stay inline: a reference costs about as much
_MAX_ULPS = 8  # a fitted channel scale is searched within ± this many ulps of the ratio
_CHECKS = 16  # random inputs on which the two files must agree bit for bit


def safetensors_index(path: Path) -> dict[str, tuple[np.ndarray, int, int]]:
    """name → (tensor, offset in the file (bytes), length (bytes)) of a safetensors file,
    from its header (8-byte little-endian length, then JSON), without torch."""
    data = path.read_bytes()
    try:
        (size,) = struct.unpack("<Q", data[:8])
        header = json.loads(data[8:8 + size])
        out = {}
        for name, entry in header.items():
            if name == "__metadata__":
                continue
            begin, end = entry["data_offsets"]
            start, dtype = 8 + size + begin, np.dtype(_DTYPES[entry["dtype"]])
            if begin > end or 8 + size + end > len(data):
                raise ValueError(f"{name} lies outside the file")
            tensor = np.frombuffer(data, dtype, (end - begin) // dtype.itemsize, start)
            out[name] = (tensor.reshape(entry["shape"]), start, end - begin)
    except (struct.error, ValueError, KeyError, TypeError) as err:
        raise CheckpointError(f"{path}: not a readable safetensors file ({err})") from None
    return out


def channel_scale(raw: np.ndarray, folded: np.ndarray) -> np.ndarray | None:
    """s [C] float32 with f32(raw[c] · s[c]) == folded[c] bit for bit for every output
    channel c (axis 0), or None when some channel has no such scale."""
    channels = raw.shape[0]
    raw, folded = raw.reshape(channels, -1), folded.reshape(channels, -1)
    scale = np.empty(channels, np.float32)
    for c in range(channels):
        nonzero = raw[c] != 0
        ratio = np.median(folded[c][nonzero].astype(np.float64) / raw[c][nonzero]) \
            if nonzero.any() else 1.0
        base = int(np.float32(ratio).view(np.int32))
        for step in sorted(range(-_MAX_ULPS, _MAX_ULPS + 1), key=abs):
            candidate = np.int32(base + step).view(np.float32)
            if np.array_equal(raw[c] * candidate, folded[c]):
                scale[c] = candidate
                break
        else:
            return None
    return scale


def share_weights(onnx_path: str | Path, checkpoint: str | Path | None = None
                  ) -> dict[str, int]:
    """Rewrite ``onnx_path`` to read its weights from ``checkpoint`` (default: the same
    stem's ``.safetensors``, which must sit in the same directory).

    Returns ``{"shared_bytes", "inline_bytes", "onnx_bytes"}``: the initializer bytes now
    read from the checkpoint, those left in the file, and the new file's size.
    """
    try:
        import onnx
        from onnx import TensorProto, helper, numpy_helper
    except ImportError:
        raise MissingDependencyError("sharing an export's weights needs onnx: pip install "
                                     "'pilot-uav[train]'") from None
    onnx_path = Path(onnx_path)
    checkpoint = Path(checkpoint) if checkpoint else onnx_path.with_suffix(".safetensors")
    if checkpoint.resolve().parent != onnx_path.resolve().parent:
        raise CheckpointError(f"{checkpoint}: the checkpoint must sit beside {onnx_path}")
    if not checkpoint.is_file():
        raise CheckpointError(f"{checkpoint}: no such checkpoint")
    try:
        model = onnx.load(str(onnx_path))  # external data (a shared file) loaded inline
    except Exception as err:  # onnx raises its own exception types
        raise CheckpointError(f"{onnx_path}: not a loadable ONNX model ({err})") from None
    original = model.SerializeToString()
    index = safetensors_index(checkpoint)
    by_bytes = {(t.dtype.str, t.shape, t.tobytes()): name for name, (t, _, _) in index.items()}
    meta = {p.key: p.value for p in model.metadata_props}
    divisors = [None]
    if "policy_config" in meta:  # the stem's depth normalisation (pilot.deploy.export)
        divisors.append(float(json.loads(meta["policy_config"])["max_depth_m"]))

    def reference(name: str, key: str) -> TensorProto:
        tensor, offset, length = index[key]
        proto = TensorProto(name=name, dims=tensor.shape,
                            data_type=helper.np_dtype_to_tensor_dtype(tensor.dtype),
                            data_location=TensorProto.EXTERNAL)
        for k, v in (("location", checkpoint.name), ("offset", offset), ("length", length)):
            entry = proto.external_data.add()
            entry.key, entry.value = k, str(v)
        return proto

    def rescaled(name: str, folded: np.ndarray) -> tuple[list, list] | None:
        """(initializers, nodes) computing ``folded`` from a checkpoint tensor, or None."""
        for key, (raw, _, _) in index.items():
            if raw.shape != folded.shape or raw.dtype != np.float32:
                continue
            for divisor in divisors:
                source = raw if divisor is None else raw / np.float32(divisor)
                scale = channel_scale(source, folded)
                if scale is None:
                    continue
                inits, nodes, value = [reference(f"{name}/raw", key)], [], f"{name}/raw"
                if divisor is not None:
                    inits.append(numpy_helper.from_array(np.float32(divisor), f"{name}/divisor"))
                    nodes.append(helper.make_node("Div", [value, f"{name}/divisor"],
                                                  [f"{name}/divided"]))
                    value = f"{name}/divided"
                shape = (-1,) + (1,) * (folded.ndim - 1)
                inits.append(numpy_helper.from_array(scale.reshape(shape), f"{name}/scale"))
                nodes.append(helper.make_node("Mul", [value, f"{name}/scale"], [name]))
                return inits, nodes
        return None

    initializers, nodes, shared, inline = [], [], 0, 0
    for proto in model.graph.initializer:
        value = numpy_helper.to_array(proto)
        key = by_bytes.get((value.dtype.str, value.shape, value.tobytes()))
        built = None
        if value.nbytes >= _MIN_SHARED_BYTES:
            built = ([reference(proto.name, key)], []) if key else (
                rescaled(proto.name, value) if value.ndim == 4 else None)
        if built is None:
            initializers.append(proto)
            inline += value.nbytes
        else:
            initializers += built[0]
            nodes += built[1]
            shared += value.nbytes
    model.graph.ClearField("initializer")
    model.graph.initializer.extend(initializers)
    graph_nodes = nodes + list(model.graph.node)  # the weights' nodes first (topological)
    model.graph.ClearField("node")
    model.graph.node.extend(graph_nodes)
    partial = onnx_path.with_suffix(".partial.onnx")
    partial.write_bytes(model.SerializeToString())
    try:
        _check_identical(original, partial)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    partial.replace(onnx_path)
    return {"shared_bytes": shared, "inline_bytes": inline,
            "onnx_bytes": onnx_path.stat().st_size}


def _check_identical(original: bytes, rewritten: Path) -> None:
    """Raise unless onnxruntime gives bit-identical outputs for both graphs on seeded
    random inputs (depth-like floats in [0, 5), random booleans)."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    sessions = [ort.InferenceSession(source, options, providers=["CPUExecutionProvider"])
                for source in (original, str(rewritten))]
    rng = np.random.default_rng(0)
    for _ in range(_CHECKS):
        feed: dict[str, Any] = {}
        for spec in sessions[0].get_inputs():
            shape = [d if isinstance(d, int) else 1 for d in spec.shape]
            feed[spec.name] = (rng.random(shape) < 0.5 if spec.type == "tensor(bool)"
                               else (5.0 * rng.random(shape)).astype(np.float32))
        first, second = (s.run(None, feed) for s in sessions)
        if not all(np.array_equal(a, b) for a, b in zip(first, second, strict=True)):
            raise CheckpointError(f"{rewritten}: the shared graph's outputs differ from the "
                                  "original's; the original is kept")


def main(argv: list[str] | None = None) -> int:
    paths = sys.argv[1:] if argv is None else argv
    if not paths:
        print("usage: python -m pilot.deploy.share MODEL.onnx …", file=sys.stderr)
        return 2
    for path in paths:
        stats = share_weights(path)
        mb = {key: f"{value / 1e6:.2f} MB" for key, value in stats.items()}
        print(f"{path}: {mb['shared_bytes']} read from its checkpoint, {mb['inline_bytes']} "
              f"inline; now {mb['onnx_bytes']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
