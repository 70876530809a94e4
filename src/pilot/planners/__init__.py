"""Planners behind one interface, built by name: ``pilot.planners.make("straight")``."""

from __future__ import annotations

import importlib

from pilot.planners.base import EpisodeContext, Observation, Plan, Planner
from pilot.validation import check_choice, coerce_options

#: name → "module:Class"; imported on demand so that a planner's heavy dependencies (torch,
#: osqp) load only when it is used
REGISTRY: dict[str, str] = {
    "straight": "pilot.planners.straight:StraightPlanner",
    "expert": "pilot.expert.mpc:MPCExpert",
    "pilot": "pilot.planners.student:StudentPlanner",
    "pilot-paper": "pilot.planners.student:PilotPaper",
    "pilot-s": "pilot.planners.student:PilotS",
    "pilot-a": "pilot.planners.student:PilotA",
    "pilot-h5": "pilot.planners.student:PilotH5",
    "pilot-h15": "pilot.planners.student:PilotH15",
    "ego": "pilot.baselines.ego.planner:EgoPlanner",
    "navrl": "pilot.baselines.navrl.planner:NavRLPlanner",
}


def available() -> tuple[str, ...]:
    return tuple(REGISTRY)


def planner_class(name: str) -> type[Planner]:
    """The class registered as ``name`` (its module imported now), else ConfigError."""
    check_choice(name, REGISTRY, "planner")
    module, cls_name = REGISTRY[name].split(":")
    return getattr(importlib.import_module(module), cls_name)


def make(name: str, **options) -> Planner:
    """Build a planner by name. ``options`` are the fields of its ``options_type`` (a
    dataclass): typed values, or strings (``"0.5"``, ``"none"``) coerced by field type.

    Raises:
        ConfigError: an unknown name or option (the message lists the valid ones), or an
            option value of the wrong type, NaN or inf.
    """
    cls = planner_class(name)
    return cls(**coerce_options(cls.options_type, options, f"planner {name!r}"))


__all__ = ["EpisodeContext", "Observation", "Plan", "Planner", "available", "make",
           "planner_class"]
