"""The shipped students: checkpoints, ONNX exports and their provenance (files only).

:data:`SHIPPED` maps (platform, planner name) to the stem of its files:
``<stem>.safetensors`` (the checkpoint, ``backend=torch``, ``pilot-uav[train]``),
``<stem>.onnx`` (what ``pilot.planners.make(name)`` flies on onnxruntime, the core install)
and ``<stem>.json`` (the commands, data, config, seed and training time that made them).

Quadrotor:

- ``pilot``: the generalist — varied training scenes (with walls), then DAgger with the
  expert as the labeller; the default student.
- ``pilot-paper``: the paper protocol — expert demonstrations (with DART noise) in the
  cylinder training arenas, as the paper trains PILOT.
- ``pilot-s``, ``pilot-a``, ``pilot-h5``, ``pilot-h15``: the paper's ablations, each trained
  as ``pilot-paper`` on its demonstrations (only the variant differs).

Fixed-wing: ``pilot`` and ``pilot-s``, the paper protocol on the aircraft's expert.

:data:`SHIPPED_BASELINES`: ``navrl``, the NavRL-style PPO policy (``pilot train-rl``; its
files hold a :class:`~pilot.baselines.navrl.network.NavRLNetwork`, not a student).
"""

from pathlib import Path

DIRECTORY = Path(__file__).parent
SHIPPED = {
    ("quadrotor", "pilot"): "pilot-quadrotor-cpu",
    ("quadrotor", "pilot-paper"): "pilot-paper-quadrotor-cpu",
    **{("quadrotor", v): f"{v}-quadrotor-cpu" for v in ("pilot-s", "pilot-a", "pilot-h5",
                                                        "pilot-h15")},
    ("fixedwing", "pilot"): "pilot-fixedwing-cpu",
    ("fixedwing", "pilot-s"): "pilot-s-fixedwing-cpu",
}
#: the shipped baseline policies, by (platform, planner name), files as the students'
SHIPPED_BASELINES = {("quadrotor", "navrl"): "navrl-quadrotor-cpu"}


def shipped_files(planner: str, platform: str = "quadrotor") -> dict[str, Path] | None:
    """``{"safetensors", "onnx", "json"}`` → the shipped files of ``planner`` for
    ``platform``; None when it has none."""
    stem = SHIPPED.get((platform, planner)) or SHIPPED_BASELINES.get((platform, planner))
    if stem is None:
        return None
    return {suffix: DIRECTORY / f"{stem}.{suffix}" for suffix in ("safetensors", "onnx", "json")}


SHIPPED_CHECKPOINT = shipped_files("pilot")["safetensors"]
SHIPPED_ONNX = shipped_files("pilot")["onnx"]
SHIPPED_PROVENANCE = shipped_files("pilot")["json"]

__all__ = ["SHIPPED", "SHIPPED_CHECKPOINT", "SHIPPED_ONNX", "SHIPPED_PROVENANCE",
           "shipped_files"]
