"""``pilot demo``: the shipped student beside the expert, in a few Dense-arena trials.

Flies both planners through the same trials (``pilot evaluate`` underneath, so every number
is replayable), prints the paper's columns and writes, under ``out``:

    demo.png        top view of the first trial with both paths, and their speed and
                    acceleration profiles against the limits (paper Figs. 5–6)
    summary.json    both planners' metrics (pilot.eval.metrics.summarize)
    expert/, pilot/ each planner's full evaluation directory
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from pilot.eval.montecarlo import EvaluateConfig, evaluate
from pilot.eval.report import table_markdown
from pilot.planners import make as make_planner
from pilot.sim.log import EpisodeLog
from pilot.validation import check_out_dir
from pilot.vehicles import make_vehicle
from pilot.viz import plot_top_view, plt, save_figure
from pilot.world import make_arena

COLOURS = {"expert": "tab:blue", "pilot": "tab:orange"}


DEMO_FILES = ("expert", "pilot", "summary.json", "demo.png")


def run_demo(out: str | Path = "pilot-demo", trials: int = 5, seed: int = 1000,
             arena: str = "dense", checkpoint: str | None = None, workers: int = 1,
             progress: bool = True, overwrite: bool = False) -> dict[str, Any]:
    """Evaluate the expert and the student; write the figure and ``summary.json`` into
    ``out``: empty, absent, or holding a demo of the same settings (one of others needs
    ``overwrite``; other files are refused)."""
    settings = {"arena": arena, "trials": trials, "seed": seed,
                "checkpoint": "shipped" if checkpoint is None else checkpoint}
    held = Path(out) / "summary.json"
    try:
        same = {k: json.loads(held.read_text()).get(k) for k in settings} == settings
    except (OSError, ValueError, AttributeError):
        same = False
    out = check_out_dir(out, DEMO_FILES, "a demo", overwrite, same)
    configs = [EvaluateConfig(planner=planner, arena=arena, trials=trials, seed=seed,
                              workers=workers, out=str(out / planner), overwrite=True,
                              progress=progress,
                              checkpoint=checkpoint if planner == "pilot" else None)
               for planner in ("expert", "pilot")]
    make_planner("pilot", **configs[1].options())  # a bad checkpoint fails before any flight
    logs, summaries = {}, {}
    for config in configs:
        planner = config.planner
        result = evaluate(config)
        logs[planner], summaries[planner] = result.logs, result.summary
    summary = {**settings, "planners": summaries,
               "table": table_markdown(list(summaries.values()))}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    plot_demo(make_arena("quadrotor", arena, seed), {p: v[0] for p, v in logs.items()},
              out / "demo.png")
    return summary


def plot_demo(arena, logs: dict[str, EpisodeLog], path: str | Path) -> Path:
    """Top view with each planner's path, then speed and acceleration profiles."""
    fig = plt.figure(figsize=(11, 8), dpi=120)
    grid = fig.add_gridspec(2, 2, height_ratios=(1.5, 1))
    top = fig.add_subplot(grid[0, :])
    plot_top_view(arena, None, ax=top)
    speed_ax, accel_ax = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    vehicle = make_vehicle(arena.platform)
    for name, log in logs.items():
        colour = COLOURS.get(name, "tab:gray")
        top.plot(log.position[:, 0], log.position[:, 1], color=colour, lw=1.6,
                 label=f"{name} ({log.outcome})")
        if not log.success:
            top.plot(*log.position[-1, :2], "x", color=colour, ms=9)
        speed_ax.plot(log.t, np.linalg.norm(log.velocity, axis=1), color=colour, label=name)
        accel_ax.plot(log.t, np.linalg.norm(log.acceleration, axis=1), color=colour,
                      label=name)
    top.legend(loc="upper right", fontsize=8)
    speed_ax.axhline(vehicle.max_speed, ls="--", color="0.3", label="limit")
    accel_ax.axhline(vehicle.max_acceleration, ls="--", color="0.3", label="limit")
    speed_ax.set(xlabel="t (s)", ylabel="‖v‖ (m/s)", title="speed")
    accel_ax.set(xlabel="t (s)", ylabel="‖a‖ (m/s²)", title="acceleration (actual)")
    for ax in (speed_ax, accel_ax):
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)
