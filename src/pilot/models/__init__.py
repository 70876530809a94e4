"""The shipped student: its checkpoint, its ONNX export and their provenance (files only).

``pilot.planners.make("pilot")`` flies :data:`SHIPPED_ONNX` on onnxruntime (the core
install); ``backend=torch`` loads :data:`SHIPPED_CHECKPOINT` (``pilot-uav[train]``).
:data:`SHIPPED_PROVENANCE` records the commands and seed that made them.
"""

from pathlib import Path

DIRECTORY = Path(__file__).parent
SHIPPED_CHECKPOINT = DIRECTORY / "pilot-quadrotor-cpu.safetensors"
SHIPPED_ONNX = DIRECTORY / "pilot-quadrotor-cpu.onnx"
SHIPPED_PROVENANCE = DIRECTORY / "pilot-quadrotor-cpu.json"

__all__ = ["SHIPPED_CHECKPOINT", "SHIPPED_ONNX", "SHIPPED_PROVENANCE"]
