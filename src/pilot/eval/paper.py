"""``pilot paper``: the paper's evaluation grid, flown through ``pilot evaluate``'s machinery.

The grid is one cell per (platform, arena, row); a row is a planner setting of the paper's
tables (:data:`ROWS`). The parts (:data:`PARTS`) are the paper's Tables I–VI and figures,
named by their LaTeX labels; each part needs some cells, and ``--only`` flies just those.
Output directory (``out``)::

    paper.json                  the run: trials, seed, cells, machine, versions, and the
                                configs that ran (Tables I–II)
    cells/<row>/<platform>_<arena>/
        config.json, summary.json, trials.jsonl    as ``pilot evaluate`` writes them
        figure.json             what the figures need of the cell: trial 0's path and
                                profiles at the planning rate, each success's THS and TCS
        trials/                 the per-step arrays (not kept in results/paper); a cell
                                draws no figures of its own (``figures=False``)
    cells.json                  each cell's trial time (the seconds its trials took in the
                                workers, summed over the run that concluded it), when it
                                finished and the load average then
    tables/<table>.md, .csv     Tables I–VI, ours beside the paper's
    figures/<label>.png         the paper's figures from our runs
    report.md                   all of it, with the claims checked cell by cell

``pilot.eval.paper_report.render(out)`` (``pilot paper --from DIR``) writes the tables,
figures and report from the kept files only (``paper.json``, ``cells.json``, each cell's
``summary.json`` and ``figure.json``), so a committed run redraws without flying, to the
same table bytes.

Scheduling: the trials of every cell to fly go to one queue of the worker pool, the
costliest cells' first (:func:`cell_cost`: ``mpc-all``, the paper's expert with every
obstacle point, ~8× our default's step, and the EGO-style planner in the Narrow Gap lead), so
that no worker waits at a cell's end and the run ends on short trials. A cell is concluded
(``summary.json``, ``figure.json``) as its last trial is recorded. A cell that holds a
``summary.json`` of the run's trials and seed is done and never re-flown on ``--resume``; an
interrupted cell keeps its recorded trials and flies only the rest.
"""

from __future__ import annotations

import json
import os
import platform as _platform
import shutil
import subprocess
import time
from contextlib import closing
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from pilot.domain import MAX_SEED, bounded, check_domains
from pilot.errors import ConfigError
from pilot.eval.metrics import control_changes, heading_ratios
from pilot.eval.montecarlo import (
    MAX_TRIALS,
    MAX_WORKERS,
    EvaluateConfig,
    Prepared,
    conclude,
    prepare,
    record_trial,
    run_trial,
)
from pilot.parallel import map_unordered
from pilot.sim.log import EpisodeLog
from pilot.validation import check_counts

QUADROTOR_ARENAS = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap")
FIXEDWING_ARENAS = ("sparse", "moderate", "dense")
SEVERAL = ("sparse", "moderate", "dense")  # Tables IV and V


@dataclass(frozen=True)
class Row:
    """A planner setting: how it reads, what flies it on each platform, and the paper's
    algorithm whose numbers sit beside it (None: the paper has none)."""

    label: str
    planners: dict[str, str]  # platform → registered planner name
    options: dict[str, Any] = field(default_factory=dict)
    paper: str | None = None
    cost_s: float = 0.5  # a typical trial's seconds on one core here: the run's order


ROWS: dict[str, Row] = {
    "mpc-all": Row("MPC, all points (paper)", {"quadrotor": "expert"},
                   {"obstacle_points": "all"}, "MPC", cost_s=3.0),
    "mpc": Row("MPC, nearest (ours)", {"quadrotor": "expert", "fixedwing": "expert"},
               paper="MPC", cost_s=0.8),
    "pilot-paper": Row("PILOT", {"quadrotor": "pilot-paper", "fixedwing": "pilot"},
                       paper="PILOT"),
    "pilot-s": Row("PILOT-S", {"quadrotor": "pilot-s", "fixedwing": "pilot-s"},
                   paper="PILOT-S"),
    "ego": Row("EGO-style (ours, Python)", {"quadrotor": "ego"}, paper="EGO-Planner",
               cost_s=0.7),
    "navrl": Row("NavRL-style (ours)", {"quadrotor": "navrl"}, paper="NavRL", cost_s=1.2),
    "pilot-h5": Row("PILOT-H5", {"quadrotor": "pilot-h5"}, paper="PILOT-H5"),
    "pilot-h15": Row("PILOT-H15", {"quadrotor": "pilot-h15"}, paper="PILOT-H15"),
    "pilot-a": Row("PILOT-A", {"quadrotor": "pilot-a"}, paper="PILOT-A"),
}


@dataclass(frozen=True)
class Part:
    """A table or figure: its title and the cells ``(row, platform, arena)`` it needs."""

    title: str
    cells: tuple[tuple[str, str, str], ...] = ()
    kind: str = "table"  # or "figure", or "config" (Tables I–II: no cells)


def _grid(rows: tuple[str, ...], platform: str, arenas: tuple[str, ...]
          ) -> tuple[tuple[str, str, str], ...]:
    return tuple((r, platform, a) for a in arenas for r in rows)


TABLE3_ROWS = ("mpc-all", "mpc", "pilot-paper", "pilot-s", "ego", "navrl")
PARTS: dict[str, Part] = {
    "table1": Part("Table I: policy training", kind="config"),
    "table2": Part("Table II: the expert's constraints and weights", kind="config"),
    "table3": Part("Table III: quadrotors, six arenas",
                   _grid(TABLE3_ROWS, "quadrotor", QUADROTOR_ARENAS)),
    "table4": Part("Table IV: history length k",
                   _grid(("pilot-h5", "pilot-paper", "pilot-h15"), "quadrotor", SEVERAL)),
    "table5": Part("Table V: PILOT against PILOT-A",
                   _grid(("pilot-paper", "pilot-a"), "quadrotor", SEVERAL)),
    "table6": Part("Table VI: fixed-wing aircraft",
                   _grid(("mpc", "pilot-paper", "pilot-s"), "fixedwing", FIXEDWING_ARENAS)),
    "mc_trajectory": Part("fig:mc_trajectory: trajectories in the six arenas",
                          _grid(("pilot-paper", "pilot-s", "mpc"), "quadrotor",
                                QUADROTOR_ARENAS), "figure"),
    "traj_vel_acc_quad": Part("fig:traj_vel_acc_quad: speed and acceleration, Dense",
                              _grid(("pilot-paper", "pilot-s", "mpc"), "quadrotor",
                                    ("dense",)), "figure"),
    "traj_vel_acc_fix": Part("fig:traj_vel_acc_fix: speed and acceleration, fixed-wing Dense",
                             _grid(("pilot-paper", "pilot-s", "mpc"), "fixedwing",
                                   ("dense",)), "figure"),
    "statistical_data": Part("fig:statistical_data: THS and TCS of PILOT and PILOT-A",
                             _grid(("pilot-paper", "pilot-a"), "quadrotor", SEVERAL),
                             "figure"),
    "traj_vx_vy": Part("fig:traj_vx_vy: v_x and v_y of PILOT and PILOT-A, Dense",
                       _grid(("pilot-paper", "pilot-a"), "quadrotor", ("dense",)), "figure"),
}
RUN_FILES = ("paper.json", "cells.json", "cells", "tables", "figures", "report.md")
#: how much longer a trial of an arena takes than the row's ``cost_s`` (the run's order):
#: in the Narrow Gap the planners wait, turn back and search (the EGO-style planner's
#: failing A* searches most of all)
ARENA_COST = {"narrow_gap": 2.0}
ROW_ARENA_COST = {("ego", "narrow_gap"): 10.0}


@dataclass(frozen=True)
class PaperConfig:
    """One ``pilot paper`` run. ``only``: part names (empty: all); ``planners``: planner
    names added as rows of Table III (each with its default options)."""

    out: str
    trials: int = bounded(100, ge=1, le=MAX_TRIALS, unit="trials a cell", kind="computational",
                          note="a run must end; the paper flies 100 a cell")
    seed: int = bounded(1000, ge=0, le=MAX_SEED, kind="definition")
    only: tuple[str, ...] = ()
    planners: tuple[str, ...] = ()
    workers: int = bounded(2, ge=1, le=MAX_WORKERS, unit="processes", kind="computational",
                           note="no machine here has more cores")
    executor: str = "process"
    ray_address: str | None = None
    resume: bool = False
    overwrite: bool = False
    progress: bool = True

    def __post_init__(self) -> None:
        from pilot.planners import available as names

        check_domains(self)
        check_counts(self, ("trials", "workers"))  # the types (check_domains: the ranges)
        check_counts(self, ("seed",), minimum=0)
        unknown = [p for p in self.only if p not in PARTS]
        if unknown:
            raise ConfigError(f"--only: unknown part {unknown[0]!r} (known: "
                              f"{', '.join(PARTS)})")
        for name in self.planners:
            if name not in names():
                raise ConfigError(f"--planners: unknown planner {name!r} (known: "
                                  f"{', '.join(names())})")
            if name in ROWS:
                raise ConfigError(f"--planners: {name} is already a row of the grid")
        if self.resume and self.overwrite:
            raise ConfigError("choose one of --resume and --overwrite")

    def rows(self) -> dict[str, Row]:
        added = {name: Row(f"{name} (added)", {"quadrotor": name}) for name in self.planners}
        return {**ROWS, **added}

    def parts(self) -> dict[str, Part]:
        """The parts asked for; Table III carries the added planners' rows."""
        chosen = {k: v for k, v in PARTS.items() if not self.only or k in self.only}
        if "table3" in chosen and self.planners:
            t3 = chosen["table3"]
            chosen["table3"] = Part(t3.title, t3.cells + _grid(self.planners, "quadrotor",
                                                               QUADROTOR_ARENAS))
        return chosen

    def cells(self) -> list[tuple[str, str, str]]:
        """Every cell the parts need, once, the costliest first (:func:`cell_cost`)."""
        rows = self.rows()
        seen: dict[tuple[str, str, str], None] = {}
        for part in self.parts().values():
            seen.update(dict.fromkeys(part.cells))
        return sorted(seen, key=lambda c: -cell_cost(rows[c[0]], c))  # stable: part order


def cell_cost(row: Row, cell: tuple[str, str, str]) -> float:
    """A trial's expected seconds in ``cell`` (row, platform, arena): only the run's order
    (the longest first, so the last trials to finish are short) depends on it."""
    name, _, arena = cell
    return row.cost_s * ROW_ARENA_COST.get((name, arena), ARENA_COST.get(arena, 1.0))


def cell_dir(out: str | Path, cell: tuple[str, str, str]) -> Path:
    row, platform, arena = cell
    return Path(out) / "cells" / row / f"{platform}_{arena}"


# -- the run's record ----------------------------------------------------------------------

def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo), as every recorded run names its machine."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return _platform.processor() or "unknown"


def _commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        done = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here,
                              capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None


def machine() -> dict[str, Any]:
    """The machine and the versions a run used."""
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "python": _platform.python_version(),
            "system": f"{_platform.system()} {_platform.release()}", "commit": _commit(),
            "versions": {p: _version(p) for p in ("pilot-uav", "numpy", "scipy", "osqp",
                                                  "onnxruntime", "numba", "torch")}}


#: the shipped models' recipes (package data; ``pilot make NAME``)
RECIPES = Path(__file__).resolve().parents[1] / "configs" / "models"


def _recipe_training(platform: str, planner: str) -> dict[str, Any] | None:
    """The training stage of the recipe that makes the shipped ``planner`` for ``platform``,
    as its YAML holds it (read without the recipe machinery, which needs torch)."""
    import yaml

    for path in sorted(RECIPES.glob("*.yaml")):
        recipe = yaml.safe_load(path.read_text())
        if recipe.get("platform") == platform and recipe.get("planner") == planner:
            return recipe.get("train")
    return None


def configs_that_ran() -> dict[str, Any]:
    """Tables I–II as the code holds them: the shipped paper-protocol students' model
    config and provenance, the training stage of the recipe that made each, and the
    expert's and vehicles' parameters per platform."""
    from dataclasses import asdict

    from pilot.deploy import Runtime
    from pilot.expert.config import MPCExpertConfig
    from pilot.models import shipped_files
    from pilot.vehicles import make_vehicle

    students = {}
    for platform, planner in (("quadrotor", "pilot-paper"), ("fixedwing", "pilot")):
        files = shipped_files(planner, platform)
        provenance = json.loads(files["json"].read_text())
        training = _recipe_training(platform, planner)
        students[platform] = {"model": files["onnx"].name,
                              "config": Runtime(files["onnx"]).config,
                              "training": provenance.get("training", {}),
                              "training_config": training}
    experts = {}
    for platform in ("quadrotor", "fixedwing"):
        vehicle = make_vehicle(platform)
        experts[platform] = {**asdict(MPCExpertConfig.for_platform(platform)),
                             "max_speed": vehicle.max_speed,
                             "min_speed": getattr(vehicle.config, "min_speed", 0.0),
                             "max_acceleration": vehicle.max_acceleration}
    return {"students": students, "experts": experts}


def _write_json(path: Path, data: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=str) + "\n")
    os.replace(tmp, path)


def _read_json(path: Path, what: str) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: missing ({what})") from None
    except (OSError, ValueError) as err:
        raise ConfigError(f"{path}: not readable as {what} ({err})") from None


# -- the figures' data ---------------------------------------------------------------------

def _rounded(a: np.ndarray, digits: int = 3) -> list:
    return np.round(np.asarray(a, float), digits).tolist()


def figure_data(logs: list[EpisodeLog]) -> dict[str, Any]:
    """What the figures need of one cell: trial 0 (the cell's first seed) at the planning
    rate — time, position, velocity and the flown acceleration — and each successful
    trial's THS and TCS terms' means (the paper's per-trial μ: Σ r / (T − 1), Σ ‖Δu‖ /
    (T − 1))."""
    first = logs[0]
    i = first.plan_index
    ths, tcs = [], []
    for log in logs:
        if log.success:
            r, du = heading_ratios(log), control_changes(log)
            if len(r) >= 2:
                ths.append(float(r.sum() / (len(r) - 1)))
            if len(du) >= 1:
                tcs.append(float(du.mean()))
    return {"seed": first.seed, "outcome": first.outcome, "t": _rounded(first.t[i]),
            "position": _rounded(first.position[i]), "velocity": _rounded(first.velocity[i]),
            "acceleration": _rounded(first.acceleration[i]),
            "max_speed": first.max_speed, "max_acceleration": first.max_acceleration,
            "min_speed": first.min_speed, "ths": _rounded(ths, 5), "tcs": _rounded(tcs, 5)}


# -- flying ---------------------------------------------------------------------------------

def summary_done(directory: Path, trials: int, seed: int) -> bool:
    """Whether an evaluation directory holds a finished run of ``trials`` from ``seed``: a
    summary that passes its schema (one that does not, torn or tampered, is flown again)."""
    from pilot.eval.records import check_summary

    path = directory / "summary.json"
    try:
        s = check_summary(json.loads(path.read_text()), path, trials=trials)
    except (OSError, ValueError):  # ConfigError is a ValueError
        return False
    return s["seed"] == seed


def _cell_done(directory: Path, trials: int, seed: int) -> bool:
    """Whether a cell holds a finished run (:func:`summary_done`) and its figure data."""
    return summary_done(directory, trials, seed) and (directory / "figure.json").exists()


def _prepare(config: PaperConfig) -> dict[str, Any]:
    out = Path(config.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: the output directory is a file")
    existing = [n for n in RUN_FILES if (out / n).exists()]
    if existing and not (config.resume or config.overwrite):
        raise ConfigError(f"{out} already holds a paper run ({', '.join(existing)}); pass "
                          f"--resume to complete it or --overwrite to replace it")
    if config.overwrite:
        for name in existing:
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    record = {"trials": config.trials, "seed": config.seed}
    if config.resume and (out / "paper.json").exists():
        previous = _read_json(out / "paper.json", "a paper run's record")
        for key, value in record.items():
            if previous.get(key) != value:
                raise ConfigError(f"{out} was run with {key} {previous.get(key)}, not "
                                  f"{value}; use another --out or --overwrite")
        added = sorted(set(previous.get("planners", [])) | set(config.planners))
        record["runs"] = previous.get("runs", [])
    else:
        added = list(config.planners)
    out.mkdir(parents=True, exist_ok=True)
    record.update(planners=added, machine=machine(), configs=configs_that_ran(),
                  rows={k: {"label": r.label, "planners": r.planners, "options": r.options,
                            "paper": r.paper} for k, r in config.rows().items()
                        if k in ROWS or k in added})
    _write_json(out / "paper.json", record)
    return record


def _fly(key: str, config: EvaluateConfig, seed: int) -> tuple[str, EpisodeLog, float]:
    """One trial of the cell ``key`` (in a worker): the key, its log, its seconds."""
    started = time.perf_counter()
    log = run_trial(config, seed, None)
    return key, log, time.perf_counter() - started


def run(config: PaperConfig) -> Path:
    """Fly every missing cell of the parts asked for; returns ``out``, which
    :func:`pilot.eval.paper_report.render` then draws (``pilot paper`` does both). Each
    cell is a ``pilot.eval.montecarlo`` evaluation (same seeds, same files) whose trials
    share the run's one queue; each cell's trial time is recorded in ``cells.json`` and the
    run's wall time in ``paper.json``'s ``runs`` as they finish."""
    from tqdm import tqdm

    out = Path(config.out)
    started, started_utc = time.perf_counter(), _utc(time.time())
    record = _prepare(config)
    rows = config.rows()
    walls_path = out / "cells.json"
    walls = _read_json(walls_path, "cell trial times") if walls_path.exists() else {}
    prepared: dict[str, Prepared] = {}
    for cell in config.cells():
        row, platform, arena = cell
        directory = cell_dir(out, cell)
        if not _cell_done(directory, config.trials, config.seed):
            prepared[f"{row}/{platform}_{arena}"] = prepare(EvaluateConfig(
                planner=rows[row].planners[platform], platform=platform, arena=arena,
                trials=config.trials, seed=config.seed, workers=config.workers,
                out=str(directory), planner_options=dict(rows[row].options),
                executor=config.executor, ray_address=config.ray_address,
                resume=directory.exists(), progress=False, figures=False))
    jobs = [(key, p.config, seed) for key, p in prepared.items() for seed in p.missing]
    left = {key: len(p.missing) for key, p in prepared.items()}
    seconds = dict.fromkeys(prepared, 0.0)

    def conclude_cell(key: str) -> None:
        result = conclude(prepared[key])
        _write_json(prepared[key].out / "figure.json", figure_data(result.logs))
        walls[key] = {"trial_s": round(seconds[key], 1), "finished_utc": _utc(time.time()),
                      "load_average_at_finish": [round(x, 2) for x in os.getloadavg()]}
        _write_json(walls_path, dict(sorted(walls.items())))

    for key in [k for k, n in left.items() if n == 0]:  # resumed with every trial recorded
        conclude_cell(key)
    results = map_unordered(_fly, jobs, config.workers, config.executor, config.ray_address)
    with closing(results), tqdm(total=len(jobs), desc="pilot paper", unit="trial",
                                disable=not config.progress) as bar:
        for key, log, trial_s in results:
            record_trial(prepared[key].out, log)
            seconds[key] += trial_s
            left[key] -= 1
            if left[key] == 0:
                conclude_cell(key)
            bar.update()
    runs = [*record.get("runs", []), {"started_utc": started_utc, "trials": len(jobs),
                                      "wall_s": round(time.perf_counter() - started, 1)}]
    _write_json(out / "paper.json", {**record, "runs": runs})
    return out


def _utc(seconds: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(seconds))
