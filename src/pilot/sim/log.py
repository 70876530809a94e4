"""The episode log: what one trial did, at the physics rate, plus one row per plan.

Arrays (N physics samples, P plans), world frame, SI units:
``t`` float[N] s; ``position``, ``velocity``, ``acceleration`` (actual), ``acceleration_cmd``
(the plan's acceleration that the tracker was given) float[N, 3]; ``yaw`` float[N] rad;
``clearance`` float[N] m (exact SDF of the vehicle centre); ``plan_index`` int[P] (the
sample at which each plan was made) and ``plan_compute_s`` float[P] s.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pilot.errors import ConfigError

ARRAYS = ("t", "position", "velocity", "acceleration", "acceleration_cmd", "yaw", "clearance",
          "plan_index", "plan_compute_s")


@dataclass
class EpisodeLog:
    seed: int
    platform: str
    arena: str
    start: np.ndarray
    goal: np.ndarray
    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    acceleration_cmd: np.ndarray
    yaw: np.ndarray
    clearance: np.ndarray
    plan_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    plan_compute_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    outcome: str | None = None
    planner: str = ""
    fallbacks: int = 0
    nonfinite_pixels: int = 0  # depth pixels a planner read as max range (NaN/inf)
    max_speed: float | None = None  # the vehicle's limits (m/s, m/s²; None: not recorded)
    max_acceleration: float | None = None
    min_speed: float | None = None  # the stall bound (m/s; the fixed-wing's; None: none)
    under_speed_commands: int = 0  # physics steps whose planned speed fell below min_speed
    #: planner events counted over the trial (``Plan.info["events"]``: e.g. the ``ego``
    #: planner's replans, their failures, emergency stops and A* failures)
    events: dict[str, int] = field(default_factory=dict)
    _n: int = 0
    _plans: list[tuple[int, float]] = field(default_factory=list)

    @classmethod
    def allocate(cls, capacity: int, *, seed: int, platform: str, arena: str,
                 start: np.ndarray, goal: np.ndarray, max_speed: float | None = None,
                 max_acceleration: float | None = None,
                 min_speed: float | None = None) -> EpisodeLog:
        vec = lambda: np.zeros((capacity, 3))  # noqa: E731
        return cls(seed, platform, arena, np.array(start), np.array(goal), np.zeros(capacity),
                   vec(), vec(), vec(), vec(), np.zeros(capacity), np.zeros(capacity),
                   max_speed=max_speed, max_acceleration=max_acceleration,
                   min_speed=min_speed)

    def record(self, t: float, state: Any, acceleration_cmd: np.ndarray,
               clearance: float, speed_cmd: float | None = None) -> None:
        """One physics sample; ``speed_cmd``: the plan's speed there (m/s), counted when it
        falls below ``min_speed`` (the vehicle clips it)."""
        i = self._n
        if self.min_speed is not None and speed_cmd is not None and speed_cmd < self.min_speed:
            self.under_speed_commands += 1
        self.t[i] = t
        self.position[i], self.velocity[i] = state.position_w, state.velocity_w
        self.acceleration[i], self.acceleration_cmd[i] = state.acceleration_w, acceleration_cmd
        self.yaw[i], self.clearance[i] = state.yaw, clearance
        self._n += 1

    @property
    def recorded(self) -> int:
        """Physics samples recorded so far (the next free row of the arrays)."""
        return self._n

    def count_recorded(self, count: int, speed_cmd: np.ndarray) -> None:
        """Count ``count`` samples that a kernel wrote at the next free rows, as ``record``
        counts each (``speed_cmd``: float[count], the plan's speeds there, m/s)."""
        if self.min_speed is not None:
            self.under_speed_commands += int(np.count_nonzero(speed_cmd < self.min_speed))
        self._n += count

    def record_plan(self, step: int, plan: Any) -> None:
        self._plans.append((step, plan.compute_s))
        self.fallbacks += int(bool(plan.info.get("fallback", False)))
        self.nonfinite_pixels += int(plan.info.get("nonfinite_pixels", 0))
        for event in plan.info.get("events", ()):
            self.events[event] = self.events.get(event, 0) + 1

    def finish(self, outcome: str) -> None:
        """Trim the arrays to what was recorded and set the outcome."""
        n = self._n
        for name in ARRAYS[:7]:
            setattr(self, name, getattr(self, name)[:n].copy())
        self.plan_index = np.array([p[0] for p in self._plans], dtype=np.int64)
        self.plan_compute_s = np.array([p[1] for p in self._plans], dtype=float)
        self.outcome = outcome

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    @property
    def path_length_m(self) -> float:
        return float(np.linalg.norm(np.diff(self.position, axis=0), axis=1).sum())

    @property
    def min_clearance_m(self) -> float:
        """Closest approach of the vehicle centre to an obstacle surface (m)."""
        return float(self.clearance.min()) if len(self.clearance) else float("inf")

    def share_above(self, values: np.ndarray, limit: float | None) -> float | None:
        """The share of flight time (physics samples, evenly spaced) at which ‖values‖ (a
        logged float[N, 3]) exceeds ``limit``; None without a limit or a sample."""
        if limit is None or not len(values):
            return None
        return float(np.mean(np.linalg.norm(values, axis=1) > limit))

    @property
    def over_speed_share(self) -> float | None:
        """Share of flight time with the flown speed above the vehicle's limit."""
        return self.share_above(self.velocity, self.max_speed)

    @property
    def over_acceleration_share(self) -> float | None:
        """Share of flight time with the flown acceleration above the vehicle's limit."""
        return self.share_above(self.acceleration, self.max_acceleration)

    @property
    def under_speed_share(self) -> float | None:
        """Share of flight time with the flown speed below the stall bound (None: no bound)."""
        if self.min_speed is None or not len(self.velocity):
            return None
        return float(np.mean(np.linalg.norm(self.velocity, axis=1) < self.min_speed))

    @property
    def under_speed_command_share(self) -> float | None:
        """Share of flight time at which the plan asked for a speed below the stall bound
        (over the physics steps flown on a plan: every sample but the initial state)."""
        if self.min_speed is None or len(self.t) < 2:
            return None
        return self.under_speed_commands / (len(self.t) - 1)

    @property
    def mean_compute_s(self) -> float:
        return float(self.plan_compute_s.mean()) if len(self.plan_compute_s) else 0.0

    def summary(self) -> dict[str, Any]:
        """One JSON-serialisable row (the ``trials.jsonl`` line)."""
        clearance = self.min_clearance_m
        return {"seed": self.seed, "outcome": self.outcome, "planner": self.planner,
                "min_clearance_m": clearance if np.isfinite(clearance) else None,
                "length_m": self.path_length_m, "duration_s": float(self.t[-1]),
                "mean_compute_ms": 1e3 * self.mean_compute_s, "plans": len(self.plan_index),
                "fallbacks": self.fallbacks, "nonfinite_pixels": self.nonfinite_pixels,
                "over_speed_share": self.over_speed_share,
                "over_acceleration_share": self.over_acceleration_share,
                "under_speed_share": self.under_speed_share,
                "under_speed_command_share": self.under_speed_command_share,
                "events": dict(sorted(self.events.items()))}

    def save_npz(self, path: str | Path) -> Path:
        """Write the arrays and metadata atomically (a temporary file, then a rename)."""
        path = Path(path)
        meta = {"seed": self.seed, "platform": self.platform, "arena": self.arena,
                "planner": self.planner, "outcome": self.outcome, "fallbacks": self.fallbacks,
                "nonfinite_pixels": self.nonfinite_pixels,
                "start": self.start.tolist(), "goal": self.goal.tolist(),
                "max_speed": self.max_speed, "max_acceleration": self.max_acceleration,
                "min_speed": self.min_speed, "under_speed_commands": self.under_speed_commands,
                "events": self.events}
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")  # opened as any file: 0644
        try:
            with open(tmp, "wb") as f:
                np.savez(f, meta=json.dumps(meta), **{k: getattr(self, k) for k in ARRAYS})
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> EpisodeLog:
        path = Path(path)
        try:
            with np.load(path) as data:
                meta = json.loads(str(data["meta"]))
                arrays = {k: data[k] for k in ARRAYS}
            return cls(meta["seed"], meta["platform"], meta["arena"], np.array(meta["start"]),
                       np.array(meta["goal"]), outcome=meta["outcome"],
                       planner=meta["planner"], fallbacks=meta["fallbacks"],
                       nonfinite_pixels=meta.get("nonfinite_pixels", 0), _n=len(arrays["t"]),
                       max_speed=meta.get("max_speed"),
                       max_acceleration=meta.get("max_acceleration"),
                       min_speed=meta.get("min_speed"),
                       under_speed_commands=meta.get("under_speed_commands", 0),
                       events=meta.get("events", {}), **arrays)
        except Exception as err:  # zip, zlib, EOF, JSON and key errors of a damaged file
            why = " ".join(str(err).split())[:120]
            raise ConfigError(f"{path}: not a readable episode log "
                              f"({type(err).__name__}: {why})") from None
