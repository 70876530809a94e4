"""Tables and figures of evaluations: the paper's table layout, trajectories, profiles."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pilot.sim.log import EpisodeLog
from pilot.vehicles import Vehicle
from pilot.viz import plot_top_view, plt, save_figure
from pilot.world import Arena

OUTCOME_STYLE = {"success": ("tab:green", "successes"), "collision": ("tab:red", "collisions"),
                 "timeout": ("tab:orange", "timeouts"),
                 "out_of_bounds": ("tab:purple", "out of bounds")}
ARENA_LABELS = {"sparse": "Sparse", "moderate": "Moderate", "dense": "Dense",
                "tilted": "Tilted Cylinder", "cube": "Cube", "narrow_gap": "Narrow Gap",
                "train": "Train", "sparse-hard": "Sparse (hard)",
                "moderate-hard": "Moderate (hard)", "dense-hard": "Dense (hard)"}


def arena_label(platform: str, arena: str) -> str:
    """An arena as the docs name it (``Fixed-wing Dense`` for the aircraft's)."""
    label = ARENA_LABELS.get(arena, arena)
    return label if platform == "quadrotor" else f"Fixed-wing {label}"


def _fmt(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def table_markdown(summaries: Sequence[dict[str, Any]]) -> str:
    """The paper's Table layout (arena, algorithm, SR, D2NO, TL, CT), then THS and TCS, then
    the shares of flight time above the speed and acceleration limits (%, all trials)."""
    head = ("| Evaluation arenas | Algorithms | SR (%) | D2NO (m) | TL (m) | CT (ms) | "
            "THS μ | THS σ² | TCS μ | TCS σ² | v > limit (%) | a > limit (%) |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    rows = []
    previous = None
    for s in summaries:
        arena = ARENA_LABELS.get(s["arena"], s["arena"])
        label = arena if arena != previous else ""
        previous = arena
        rows.append(f"| {label} | {s['planner']} | {s['sr']:.0f} | {_fmt(s['d2no'])} | "
                    f"{_fmt(s['tl'])} | {_fmt(s['ct_ms'])} | {_fmt(s['ths_mean'], 4)} | "
                    f"{_fmt(s['ths_var'], 4)} | {_fmt(s['tcs_mean'], 3)} | "
                    f"{_fmt(s['tcs_var'], 3)} | {_fmt(s.get('over_speed_pct'), 2)} | "
                    f"{_fmt(s.get('over_accel_pct'), 2)} |\n")
    return head + "".join(rows)


def write_table(summaries: Sequence[dict[str, Any]], path: str | Path) -> Path:
    path = Path(path)
    path.write_text(table_markdown(summaries))
    return path


def plot_trajectories(arena: Arena, logs: Sequence[EpisodeLog], path: str | Path) -> Path:
    """Top view of ``arena`` with every trial's path, coloured by outcome. With a named arena
    each trial flies its own seed's layout: the obstacles drawn are those of ``arena``."""
    fig, ax = plot_top_view(arena, None)
    seen = set()
    for log in logs:
        colour, label = OUTCOME_STYLE[log.outcome]
        ax.plot(log.position[:, 0], log.position[:, 1], color=colour, lw=0.8, alpha=0.6,
                label=None if log.outcome in seen else label)
        if log.outcome != "success":
            ax.plot(*log.position[-1, :2], "x", color=colour, ms=6)
        seen.add(log.outcome)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{logs[0].planner}: {len(logs)} trials on {arena.platform}/{arena.name} "
                 f"(obstacles of seed {arena.seed})", fontsize=9)
    return save_figure(fig, path)


def plot_profiles(log: EpisodeLog, vehicle: Vehicle, path: str | Path) -> Path:
    """Speed and acceleration norms over time of one trial, with the vehicle's limits."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5), dpi=120, sharex=True)
    top.plot(log.t, np.linalg.norm(log.velocity, axis=1), color="tab:blue", label="speed")
    top.axhline(vehicle.max_speed, ls="--", color="0.3", label="limit")
    min_speed = getattr(vehicle.config, "min_speed", 0.0)
    if min_speed > 0:
        top.axhline(min_speed, ls="--", color="0.3")
    top.set_ylabel("‖v‖ (m/s)")
    top.legend(fontsize=8)
    bottom.plot(log.t, np.linalg.norm(log.acceleration, axis=1), color="tab:red",
                label="actual")
    bottom.plot(log.t, np.linalg.norm(log.acceleration_cmd, axis=1), color="tab:orange",
                lw=0.8, label="commanded (plan)")
    bottom.axhline(vehicle.max_acceleration, ls="--", color="0.3", label="limit")
    bottom.set_ylabel("‖a‖ (m/s²)")
    bottom.set_xlabel("t (s)")
    bottom.legend(fontsize=8)
    top.set_title(f"{log.planner} on {log.platform}/{log.arena}, seed {log.seed}: "
                  f"{log.outcome}", fontsize=9)
    return save_figure(fig, path)
