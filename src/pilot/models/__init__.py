"""The shipped students: checkpoints, ONNX exports and their provenance (files only).

:data:`SHIPPED` maps a planner name to the stem of its files: ``<stem>.safetensors`` (the
checkpoint, ``backend=torch``, ``pilot-uav[train]``), ``<stem>.onnx`` (what
``pilot.planners.make(name)`` flies on onnxruntime, the core install) and ``<stem>.json``
(the commands, data, config, seed and training time that made them).

- ``pilot``: the generalist — varied training scenes, then DAgger with the expert as the
  labeller; the default student.
- ``pilot-paper``: the paper protocol — expert demonstrations (with DART noise) in the
  cylinder training arenas, as the paper trains PILOT.
"""

from pathlib import Path

DIRECTORY = Path(__file__).parent
SHIPPED = {"pilot": "pilot-quadrotor-cpu", "pilot-paper": "pilot-paper-quadrotor-cpu"}


def shipped_files(planner: str) -> dict[str, Path] | None:
    """``{"safetensors", "onnx", "json"}`` → the shipped files of ``planner``; None when it
    has no shipped model."""
    stem = SHIPPED.get(planner)
    if stem is None:
        return None
    return {suffix: DIRECTORY / f"{stem}.{suffix}" for suffix in ("safetensors", "onnx", "json")}


SHIPPED_CHECKPOINT = shipped_files("pilot")["safetensors"]
SHIPPED_ONNX = shipped_files("pilot")["onnx"]
SHIPPED_PROVENANCE = shipped_files("pilot")["json"]

__all__ = ["SHIPPED", "SHIPPED_CHECKPOINT", "SHIPPED_ONNX", "SHIPPED_PROVENANCE",
           "shipped_files"]
