"""The deploy-only install: pilot.deploy.Runtime runs the shipped ONNX model without torch.

Run by .ci/run in a fresh venv holding only numpy, onnxruntime and pilot-uav (--no-deps).
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np

import pilot
from pilot.deploy import Runtime

if importlib.util.find_spec("torch") is not None:
    sys.exit("deploy smoke: torch is importable here; this check needs a torch-free venv")
model = Path(pilot.__file__).parent / "policy" / "models" / "pilot-quadrotor-cpu.onnx"
runtime = Runtime(model)
rng = np.random.default_rng(0)
for _ in range(12):
    depth = rng.uniform(0.5, 7.0, runtime.depth_shape).astype(np.float32)
    points = runtime.step(depth, np.array([2.0, 0.0, 0.0]), np.array([15.0, 0.0, 0.0]))
assert points.shape == runtime.output_shape and np.all(np.isfinite(points))
curve = runtime.trajectory(points)
print(f"deploy smoke: ok without torch; {model.name} → control points {points.shape}, "
      f"p(1 s) = {np.round(curve.position(1.0), 2).tolist()} m (heading frame)")
