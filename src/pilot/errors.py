"""The one exception family for bad input (docs/design.md §13).

Every error a user can cause — a malformed config or option, an unknown name, a missing,
corrupt or incompatible file, an observation of the wrong shape or units — is a
:class:`PilotError` whose message is one line naming what was wrong. ``pilot`` prints it
as ``pilot: error: <message>`` on stderr and exits 2; anything else that escapes is a bug
and keeps its traceback. Each subclass is also a ``ValueError``, so ``except ValueError``
written against earlier releases still catches them.
"""

from __future__ import annotations


class PilotError(ValueError):
    """Bad input, reported as one line."""


class ConfigError(PilotError):
    """A config file, option or CLI argument that is malformed, unknown or out of range."""


class CheckpointError(PilotError):
    """A missing, unreadable or incompatible checkpoint."""


class DatasetError(PilotError):
    """A store that is not a pilot dataset, or one with a missing or corrupt chunk."""


class RuntimeInputError(PilotError):
    """An input of the wrong shape, dtype or units, or an incompatible ONNX file."""


class NonFiniteError(PilotError):
    """A NaN or an infinity where a finite number must be (a config value, data, weights, a
    loss, a network's output)."""


class MissingDependencyError(PilotError):
    """A command or option needs an extra that is not installed (e.g. torch)."""


def require_torch(what: str):
    """``import torch``, or :class:`MissingDependencyError` naming ``what`` needs it and how
    to install it."""
    try:
        import torch
    except ImportError:
        raise MissingDependencyError(
            f"{what} needs PyTorch, which the core install leaves out: "
            f"pip install 'pilot-uav[train]'") from None
    return torch


def require_ros2(what: str) -> None:
    """Check that the ``[ros2]`` extra (cyclonedds, mcap, rosbags) is installed, or
    :class:`MissingDependencyError` naming ``what`` needs it."""
    import importlib.util

    missing = [m for m in ("cyclonedds", "mcap", "rosbags")
               if importlib.util.find_spec(m) is None]
    if missing:
        raise MissingDependencyError(f"{what} needs {', '.join(missing)}, which the core "
                                     f"install leaves out: pip install 'pilot-uav[ros2]'")


__all__ = ["CheckpointError", "ConfigError", "DatasetError", "MissingDependencyError",
           "NonFiniteError", "PilotError", "RuntimeInputError", "require_ros2",
           "require_torch"]
