"""The schemas of what an evaluation writes and the CLI reads back: a run's ``summary.json``
(one per ``pilot evaluate`` run and per ``pilot paper`` cell), ``pilot paper``'s
``paper.json`` and ``cells.json``; each checked on read for types, domains and consistency
(a success count at most its trials, outcomes that sum to the trials, a rate equal to its
counts), one :class:`~pilot.errors.ConfigError` line naming the file and the field.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pilot.errors import ConfigError
from pilot.schema import check_document, integer, listing, mapping, number, text
from pilot.sim.episode import OUTCOMES

PERCENT = {"ge": 0, "le": 100}

#: the version of ``summary.json`` this pilot writes (files without one are version 1)
SUMMARY_VERSION = 1

SUMMARY = {
    "schema_version": integer(ge=1, le=SUMMARY_VERSION, required=False),
    "planner": text(), "platform": text(), "arena": text(),
    "trials": integer(ge=1), "seed": integer(ge=0),
    "sr": number(**PERCENT),
    "d2no": number(ge=0, nullable=True), "tl": number(ge=0, nullable=True),
    "ct_ms": number(ge=0, nullable=True),
    "ths_mean": number(nullable=True), "ths_var": number(ge=0, nullable=True),
    "tcs_mean": number(nullable=True), "tcs_var": number(ge=0, nullable=True),
    "over_speed_pct": number(**PERCENT, nullable=True, required=False),
    "over_accel_pct": number(**PERCENT, nullable=True, required=False),
    "under_speed_pct": number(**PERCENT, nullable=True, required=False),
    "under_speed_cmd_pct": number(**PERCENT, nullable=True, required=False),
    "outcomes": mapping({"success": integer(ge=0)}, items=integer(ge=0)),
    "events": mapping(items=integer(ge=0), required=False),
    "world": mapping(required=False),  # the flight conditions, when not calm
}

PAPER_ROW = mapping({"label": text(), "planners": mapping(items=text()),
                     "options": mapping(), "paper": text(nullable=True, required=False)})
#: a student of Table I: its policy config and training settings
STUDENT = mapping({
    "model": text(),
    "config": mapping({"encoder_width": integer(ge=1), "encoder_output_stride": integer(ge=1),
                       "temporal": text(), "mlp_hidden": integer(ge=1),
                       "history": integer(ge=1)}),
    "training": mapping(),
    "training_config": mapping({
        "learning_rate": number(gt=0, nullable=True, required=False),
        "lr_schedule": text(required=False), "epochs": integer(ge=1, required=False),
        "batch_size": integer(ge=1, required=False)}, nullable=True, required=False)})
#: an expert of Table II: its weights and its vehicle's bounds
EXPERT = mapping({name: number(ge=0) for name in (
    "weight_goal", "weight_input", "weight_slack_linear", "weight_slack_quadratic",
    "safety_distance_m", "max_speed", "min_speed", "max_acceleration")})
PLATFORMS = ("quadrotor", "fixedwing")
PAPER_RECORD = {
    "trials": integer(ge=1), "seed": integer(ge=0), "planners": listing(text()),
    "rows": mapping(items=PAPER_ROW),
    "machine": mapping({"cpu": text(), "cores": integer(ge=1), "system": text(),
                        "python": text(), "commit": text(nullable=True),
                        "versions": mapping(items=text(nullable=True))}),
    "configs": mapping({"students": mapping({p: STUDENT for p in PLATFORMS}),
                        "experts": mapping({p: EXPERT for p in PLATFORMS})}),
    # each (resumed) run's start, trials flown and wall time, written as it ends
    "runs": listing(mapping({"started_utc": text(), "trials": integer(ge=0),
                             "wall_s": number(ge=0)}), required=False),
}
#: a cell's trial time: its trials' seconds in the workers, summed
CELL_WALL = mapping({"trial_s": number(ge=0), "finished_utc": text(),
                     "load_average_at_finish": listing(number(ge=0), min_items=1)})
_SERIES = listing(listing(number(), min_items=2))
#: a cell's first trial, as the figures draw it
FIGURE = {
    "seed": integer(ge=0), "outcome": text(), "t": listing(number(ge=0)),
    "position": _SERIES, "velocity": _SERIES, "acceleration": _SERIES,
    "max_speed": number(gt=0), "max_acceleration": number(ge=0, nullable=True),
    "min_speed": number(ge=0, nullable=True),
    "ths": listing(number()), "tcs": listing(number()),
}


def check_summary(summary: Any, where: str | Path, trials: int | None = None,
                  cell: tuple[str, str] | None = None) -> dict[str, Any]:
    """A run summary checked against :data:`SUMMARY` and for consistency: the outcomes are
    known, sum to ``trials`` and give ``sr``; ``trials`` (when given) is the run's own and
    ``cell`` its (platform, arena)."""
    where = str(where)
    s = check_document(summary, SUMMARY, where)
    unknown = sorted(set(s["outcomes"]) - set(OUTCOMES))
    if unknown:
        raise ConfigError(f"{where}: field 'outcomes' has unknown outcome(s) {unknown}; "
                          f"known: {', '.join(OUTCOMES)}")
    counted = sum(s["outcomes"].values())
    if counted != s["trials"]:
        raise ConfigError(f"{where}: the outcomes count {counted} trials, field 'trials' "
                          f"says {s['trials']}")
    rate = 100 * s["outcomes"]["success"] / s["trials"]
    if not math.isclose(s["sr"], rate, rel_tol=1e-9, abs_tol=1e-9):
        raise ConfigError(f"{where}: field 'sr'={s['sr']} is not the outcomes' success rate "
                          f"{rate:g} %")
    if trials is not None and s["trials"] != trials:
        raise ConfigError(f"{where}: field 'trials'={s['trials']}; the run flies {trials} "
                          f"a cell")
    if cell is not None and (s["platform"], s["arena"]) != cell:
        raise ConfigError(f"{where}: a summary of {s['platform']}/{s['arena']} in the folder "
                          f"of {cell[0]}/{cell[1]}")
    return s


def check_paper_record(record: Any, where: str | Path) -> dict[str, Any]:
    """``paper.json`` checked against :data:`PAPER_RECORD`."""
    return check_document(record, PAPER_RECORD, str(where))


def check_cell_walls(walls: Any, where: str | Path) -> dict[str, Any]:
    """``cells.json`` (``row/platform_arena`` → trial time and finish) checked against
    :data:`CELL_WALL`; every key names a row and a cell folder."""
    walls = check_document(walls, {}, str(where))
    for key, value in walls.items():
        if key.count("/") != 1 or "_" not in key.split("/")[1]:
            raise ConfigError(f"{where}: key {key!r} is not ROW/PLATFORM_ARENA")
        check_document({key: value}, {key: CELL_WALL}, str(where))
    return walls



def check_figure(figure: Any, where: str | Path) -> dict[str, Any]:
    """A cell's ``figure.json`` checked against :data:`FIGURE`: a known outcome, and one
    position, velocity and acceleration (of 2 or 3 axes) per time."""
    where = str(where)
    f = check_document(figure, FIGURE, where)
    if f["outcome"] not in OUTCOMES:
        raise ConfigError(f"{where}: field 'outcome' is {f['outcome']!r}, not one of "
                          f"{', '.join(OUTCOMES)}")
    for name in ("position", "velocity", "acceleration"):
        if len(f[name]) != len(f["t"]) or len({len(row) for row in f[name]} - {2, 3}):
            raise ConfigError(f"{where}: field {name!r} is not one 2- or 3-vector for each "
                              f"of the {len(f['t'])} times")
    return f
