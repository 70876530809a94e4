"""What is left of the students' shipping script: ``pilot make NAME`` ships a student now
(src/pilot/rollout/ship.py; its recipe in src/pilot/configs/models/).

Kept only for ``tools/ship_navrl.py``, which imports these three names from here; once it
takes them from the package (``pilot.models.DIRECTORY``, ``pilot.rollout.ship.machine``)
this file can go.
"""

from __future__ import annotations

from pathlib import Path

from pilot.models import DIRECTORY as MODELS
from pilot.rollout.ship import machine

ROOT = Path(__file__).resolve().parents[1]


def cpu() -> str:
    """The CPU's model name."""
    return machine().split("-core ", 1)[1]


__all__ = ["MODELS", "ROOT", "cpu"]
