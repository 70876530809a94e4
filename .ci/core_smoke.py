"""The core install: no torch, and the onboard runtime runs the shipped ONNX model.

Run by .ci/run in a fresh venv holding only ``pip install .`` (before ``pilot demo``).
"""

import importlib.util
import sys

import numpy as np

from pilot.deploy import Runtime
from pilot.models import SHIPPED_ONNX

extras = [name for name in ("torch", "torchvision", "safetensors", "onnx", "tensorboard")
          if importlib.util.find_spec(name) is not None]
if extras:
    sys.exit(f"core smoke: {', '.join(extras)} importable; the core install must not bring "
             f"them")
runtime = Runtime(SHIPPED_ONNX)
rng = np.random.default_rng(0)
for _ in range(12):
    depth = rng.uniform(0.5, 7.0, runtime.depth_shape).astype(np.float32)
    points = runtime.step(depth, np.array([2.0, 0.0, 0.0]), np.array([15.0, 0.0, 0.0]))
assert points.shape == runtime.output_shape and np.all(np.isfinite(points))
curve = runtime.trajectory(points)
print(f"core smoke: ok without torch; {SHIPPED_ONNX.name} → control points {points.shape}, "
      f"p(1 s) = {np.round(curve.position(1.0), 2).tolist()} m (heading frame)")
