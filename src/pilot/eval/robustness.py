"""``pilot robustness``: how each planner degrades under the conditions of a real flight.

A grid of Monte Carlo cells (``pilot.eval.montecarlo`` evaluations, the same seeds and files
as ``pilot evaluate``): for each planner of :data:`PLANNERS`, the calm cell in Dense and one
cell per strength of each axis of :data:`AXES` (wind with turbulence, odometry drift,
onboard compute) there, and a calm cell in each scene after the paper's real-world flights
(:data:`SCENES`), every cell's trials in one queue of the worker pool as in ``pilot paper``.
The run writes, beside the cells' folders:

- ``robustness.json``: each cell's SR with its 95 % Wilson interval, outcomes and mean CT,
  the machine and each run's wall time;
- ``robustness.md``: one table per axis, planners side by side;
- ``robustness.png``: SR against strength per axis, with the interval as a band.

Strength 0 of wind and drift is the calm cell. ``compute`` factor f: each plan takes effect
f × its measured compute time after its observation (so those cells replay only up to the
compute times' jitter); f = 1 is this machine, larger f a slower onboard computer.
"""

from __future__ import annotations

import json
import time
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pilot.domain import MAX_SEED, bounded, check_domains
from pilot.errors import ConfigError
from pilot.eval.metrics import wilson
from pilot.eval.montecarlo import (
    MAX_TRIALS,
    MAX_WORKERS,
    EvaluateConfig,
    conclude,
    prepare,
    record_trial,
)
from pilot.eval.paper import _fly, _read_json, _utc, _write_json, machine, summary_done
from pilot.parallel import map_unordered
from pilot.validation import check_counts

ARENA = "dense"
#: the planners compared, by registry name (each with its default options)
PLANNERS = ("expert", "pilot", "ego", "navrl")


@dataclass(frozen=True)
class Axis:
    """One disturbance: its label, unit, strengths and the world options of a strength
    (0, where listed, is the calm cell)."""

    label: str
    unit: str
    strengths: tuple[float, ...]
    options: Any  # strength → dict of Conditions fields


AXES = {
    "wind": Axis("mean wind, with Dryden turbulence", "m/s", (0, 2, 4, 6),
                 lambda s: {"wind_mps": s, "turbulence": True}),
    "drift": Axis("odometry drift (position %, yaw °, after 10 m)", "%", (0, 1, 3),
                  lambda s: {"drift_pct": s, "yaw_drift_deg": s}),
    "compute": Axis("onboard compute factor (latency = factor × measured CT)", "×",
                    (1, 3, 10), lambda s: {"latency_factor": s}),
}
#: the scenes after the paper's real-world flights (pilot.world.realworld), flown calm
SCENES = ("indoor", "wood", "pillars")


def cells() -> list[tuple[str, str, Any]]:
    """(planner, axis, strength) of every cell: ("…", "calm", 0) once per planner, each
    non-zero strength of each axis, and ("…", "scene", name) per scene."""
    out = []
    for planner in PLANNERS:
        out.append((planner, "calm", 0))
        out += [(planner, name, s) for name, axis in AXES.items() for s in axis.strengths
                if s]
        out += [(planner, "scene", name) for name in SCENES]
    return out


def cell_name(axis: str, strength: Any) -> str:
    return "calm" if axis == "calm" else f"{axis}-{strength:g}" if axis in AXES \
        else f"{axis}-{strength}"


def cell_arena(axis: str, strength: Any) -> str:
    return strength if axis == "scene" else ARENA


def world_options(axis: str, strength: Any) -> dict[str, Any]:
    return AXES[axis].options(strength) if axis in AXES else {}


@dataclass(frozen=True)
class RobustnessConfig:
    """One ``pilot robustness`` run."""

    out: str
    trials: int = bounded(100, ge=1, le=MAX_TRIALS, unit="trials a cell", kind="computational",
                          note="a run must end")
    seed: int = bounded(1000, ge=0, le=MAX_SEED, kind="definition")
    workers: int = bounded(2, ge=1, le=MAX_WORKERS, unit="processes", kind="computational",
                           note="no machine here has more cores")
    resume: bool = False
    progress: bool = True

    def __post_init__(self) -> None:
        check_domains(self)
        check_counts(self, ("trials", "workers"))
        check_counts(self, ("seed",), minimum=0)


def run(config: RobustnessConfig) -> Path:
    """Fly every missing cell, then write the record, the tables and the figure."""
    from tqdm import tqdm

    out = Path(config.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: the output directory is a file")
    record_path = out / "robustness.json"
    if record_path.exists() and not config.resume:
        raise ConfigError(f"{out} already holds a robustness run; pass --resume to complete "
                          f"it or choose another --out")
    previous = _read_json(record_path, "a robustness record") if record_path.exists() else {}
    for key in ("trials", "seed"):
        if previous and previous.get(key) != getattr(config, key):
            raise ConfigError(f"{out} was run with {key} {previous.get(key)}, not "
                              f"{getattr(config, key)}; use another --out")
    started, started_utc = time.perf_counter(), _utc(time.time())
    prepared = {}
    for planner, axis, strength in cells():
        directory = out / planner / cell_name(axis, strength)
        if not summary_done(directory, config.trials, config.seed):
            prepared[(planner, axis, strength)] = prepare(EvaluateConfig(
                planner=planner, arena=cell_arena(axis, strength), trials=config.trials,
                seed=config.seed, workers=config.workers, out=str(directory),
                world_options=world_options(axis, strength), resume=directory.exists(),
                progress=False, figures=False))
    jobs = [(key, p.config, seed) for key, p in prepared.items() for seed in p.missing]
    left = {key: len(p.missing) for key, p in prepared.items()}

    for key in [k for k, n in left.items() if n == 0]:  # resumed with every trial recorded
        conclude(prepared[key])
    results = map_unordered(_fly, jobs, config.workers)
    with closing(results), tqdm(total=len(jobs), desc="pilot robustness", unit="trial",
                                disable=not config.progress) as bar:
        for key, log, _ in results:
            record_trial(prepared[key].out, log)
            left[key] -= 1
            if left[key] == 0:
                conclude(prepared[key])
            bar.update()
    runs = [*previous.get("runs", []), {"started_utc": started_utc, "trials": len(jobs),
                                        "wall_s": round(time.perf_counter() - started, 1)}]
    record = {"trials": config.trials, "seed": config.seed, "arena": ARENA,
              "machine": machine(), "runs": runs, "cells": collect(out)}
    _write_json(record_path, record)
    (out / "robustness.md").write_text(tables(record))
    figure(record, out / "robustness.png")
    return out


def collect(out: Path) -> list[dict[str, Any]]:
    """Each cell's summary, as a row: planner, axis, strength, SR and its interval,
    outcomes, mean CT (ms)."""
    rows = []
    for planner, axis, strength in cells():
        path = out / planner / cell_name(axis, strength) / "summary.json"
        s = json.loads(path.read_text())
        lo, hi = wilson(s["outcomes"]["success"], s["trials"])
        rows.append({"planner": planner, "axis": axis, "strength": strength,
                     "arena": cell_arena(axis, strength), "sr": s["sr"],
                     "sr_lo": round(lo, 1), "sr_hi": round(hi, 1), "outcomes": s["outcomes"],
                     "ct_ms": s["ct_ms"], "world": s.get("world", {})})
    return rows


def series(record: dict[str, Any], planner: str, axis: str) -> list[dict[str, Any]]:
    """The cells of one planner along one axis, by strength (the calm cell at 0)."""
    rows = [r for r in record["cells"] if r["planner"] == planner and
            (r["axis"] == axis or (r["axis"] == "calm" and 0 in AXES[axis].strengths))]
    return sorted(rows, key=lambda r: r["strength"])


def _interval(row: dict[str, Any]) -> str:
    return f"{row['sr']:.0f} [{row['sr_lo']:.0f}, {row['sr_hi']:.0f}]"


def table(record: dict[str, Any], name: str) -> str:
    """One markdown table, a column per planner (SR % and its 95 % interval): a row per
    strength of the axis ``name``, or (``scenes``) a row per scene."""
    if name == "scenes":
        first, keys = "scene", SCENES
        rows = {(r["planner"], r["strength"]): r for r in record["cells"]
                if r["axis"] == "scene"}
    else:
        first, keys = f"{name} ({AXES[name].unit})", AXES[name].strengths
        rows = {(p, r["strength"]): r for p in PLANNERS for r in series(record, p, name)}
    lines = [f"| {first} | " + " | ".join(PLANNERS) + " |",
             "|---" * (len(PLANNERS) + 1) + "|"]
    for key in keys:
        label = key if isinstance(key, str) else f"{key:g}"
        lines.append(f"| {label} | " + " | ".join(_interval(rows[(p, key)]) for p in PLANNERS)
                     + " |")
    return "\n".join(lines) + "\n"


def headings() -> dict[str, str]:
    """The tables of a run, by name (each axis, then ``scenes``), with their headings."""
    return {**{name: axis.label for name, axis in AXES.items()},
            "scenes": "the scenes after the paper's real-world flights, calm"}


def tables(record: dict[str, Any]) -> str:
    """Markdown: each of :func:`headings`' tables under its heading."""
    return "\n".join(f"**{heading}**\n\n{table(record, name)}"
                     for name, heading in headings().items())


def figure(record: dict[str, Any], path: Path) -> None:
    """SR against strength, one panel per axis, a line and its interval band per planner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(AXES) + 1, figsize=(4.2 * (len(AXES) + 1), 3.4),
                             sharey=True)
    for ax, (name, axis) in zip(axes, AXES.items(), strict=False):
        for planner in PLANNERS:
            rows = series(record, planner, name)
            x = [r["strength"] for r in rows]
            line, = ax.plot(x, [r["sr"] for r in rows], marker="o", label=planner)
            ax.fill_between(x, [r["sr_lo"] for r in rows], [r["sr_hi"] for r in rows],
                            color=line.get_color(), alpha=0.15, linewidth=0)
        ax.set_xlabel(f"{name} ({axis.unit})")
        ax.set_title(axis.label, fontsize=8)
        if name == "compute":
            ax.set_xscale("log")
            ax.set_xticks(axis.strengths, [f"{s:g}" for s in axis.strengths])
        ax.grid(alpha=0.3)
    ax, width = axes[-1], 0.8 / len(PLANNERS)
    for i, planner in enumerate(PLANNERS):
        rows = [next(r for r in record["cells"] if r["planner"] == planner
                     and r["axis"] == "scene" and r["strength"] == scene) for scene in SCENES]
        x = [k + (i - (len(PLANNERS) - 1) / 2) * width for k in range(len(SCENES))]
        sr = [r["sr"] for r in rows]
        ax.bar(x, sr, width, yerr=[[v - r["sr_lo"] for v, r in zip(sr, rows, strict=True)],
                                   [r["sr_hi"] - v for v, r in zip(sr, rows, strict=True)]],
               capsize=2, label=planner)
    ax.set_xticks(range(len(SCENES)), SCENES)
    ax.set_title("the paper's real-world scenes, calm", fontsize=8)
    axes[0].set_ylabel(f"SR in {ARENA} (%), 95 % interval")
    axes[0].set_ylim(0, 102)
    axes[-1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
