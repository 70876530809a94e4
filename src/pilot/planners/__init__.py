"""Planners behind one interface, built by name: ``pilot.planners.make("straight")``."""

from __future__ import annotations

import importlib
import inspect

from pilot.planners.base import EpisodeContext, Observation, Plan, Planner
from pilot.validation import check_choice

#: name → "module:Class"; imported on demand so that a planner's heavy dependencies (torch,
#: osqp) load only when it is used
REGISTRY: dict[str, str] = {
    "straight": "pilot.planners.straight:StraightPlanner",
    "expert": "pilot.expert.mpc:MPCExpert",
    "pilot": "pilot.policy.planner:StudentPlanner",
    "pilot-s": "pilot.policy.planner:PilotS",
    "pilot-a": "pilot.policy.planner:PilotA",
    "pilot-h5": "pilot.policy.planner:PilotH5",
    "pilot-h15": "pilot.policy.planner:PilotH15",
}


def available() -> tuple[str, ...]:
    return tuple(REGISTRY)


def make(name: str, **options) -> Planner:
    """Build a planner by name; ``options`` go to its constructor.

    Raises:
        ValueError: unknown name (the message lists the valid ones) or unknown option.
    """
    check_choice(name, REGISTRY, "planner")
    module, cls_name = REGISTRY[name].split(":")
    cls = getattr(importlib.import_module(module), cls_name)
    accepted = inspect.signature(cls).parameters
    takes_any = any(p.kind is p.VAR_KEYWORD for p in accepted.values())  # checks its own
    unknown = sorted(set(options) - set(accepted))
    if unknown and not takes_any:
        raise ValueError(f"planner {name!r} has no option(s) {unknown}; it takes: "
                         f"{', '.join(accepted) or 'none'}")
    return cls(**options)


__all__ = ["EpisodeContext", "Observation", "Plan", "Planner", "available", "make"]
