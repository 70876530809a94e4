"""Monte Carlo evaluation: ``pilot evaluate`` as an importable function.

Trial ``i`` uses seed ``seed + i`` for the arena (a named arena is regenerated from it; a
saved arena file stays as it is) and for the sensor noise. Trials are independent, so the
results are the same for any number of workers or executor. Output directory::

    config.json          the resolved evaluation config (checked on --resume)
    trials/<seed>.npz    each trial's arrays (EpisodeLog.save_npz), written atomically
    trials.jsonl         one line per finished trial (appended as trials finish)
    summary.json         the metrics (pilot.eval.metrics.summarize) and outcome counts
    table.md             the paper's table layout
    trajectories.png     top view with every trial's path
    profiles.png         speed and acceleration over time of one trial, with the limits

An interrupted run keeps every finished trial; ``resume=True`` runs only the missing ones.
"""

from __future__ import annotations

import json
import os
import shutil
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pilot.errors import ConfigError
from pilot.eval.metrics import summarize
from pilot.parallel import EXECUTORS, map_unordered
from pilot.planners import make as make_planner
from pilot.sim.episode import Episode, EpisodeConfig, run_episode, typed_options
from pilot.sim.log import EpisodeLog
from pilot.validation import check_choice, fingerprint
from pilot.vehicles import make_vehicle
from pilot.world import PLATFORMS, Arena, make_arena

RESULT_FILES = ("config.json", "trials.jsonl", "trials", "summary.json", "table.md",
                "trajectories.png", "profiles.png")
# settings that do not change the results, so a resumed run may differ in them
RUN_ONLY = ("workers", "executor", "ray_address", "overwrite", "resume", "progress")


@dataclass(frozen=True)
class EvaluateConfig:
    """One Monte Carlo evaluation. ``arena`` is a name or the path of an arena JSON file."""

    planner: str
    platform: str = "quadrotor"
    arena: str = "dense"
    trials: int = 100
    seed: int = 1000
    workers: int = 1
    out: str = "out/evaluate"
    planner_options: dict[str, Any] = field(default_factory=dict)
    checkpoint: str | None = None
    executor: str = "process"
    ray_address: str | None = None
    overwrite: bool = False
    resume: bool = False
    progress: bool = True
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)

    def __post_init__(self) -> None:
        check_choice(self.platform, PLATFORMS, "platform")
        check_choice(self.executor, EXECUTORS, "executor")
        if not (isinstance(self.trials, int) and self.trials >= 1):
            raise ConfigError(f"trials must be a positive integer, got {self.trials!r}")
        if not (isinstance(self.workers, int) and self.workers >= 1):
            raise ConfigError(f"workers must be a positive integer, got {self.workers!r}")
        if self.overwrite and self.resume:
            raise ConfigError("choose one of overwrite and resume")
        typed_options(self)

    @property
    def arena_is_file(self) -> bool:
        return self.arena.endswith(".json")

    def options(self) -> dict[str, Any]:
        options = dict(self.planner_options)
        if self.checkpoint is not None:
            options["checkpoint"] = self.checkpoint
        return options

    def arena_for(self, seed: int, saved: Arena | None = None) -> Arena:
        return saved if saved is not None else make_arena(self.platform, self.arena, seed)

    def fingerprint(self) -> dict[str, Any]:
        """What the output records and a resumed run must match."""
        return fingerprint(self, RUN_ONLY)


@dataclass
class EvaluationResult:
    summary: dict[str, Any]
    logs: list[EpisodeLog]
    out: Path


_PLANNER_CACHE: dict[str, Any] = {}


def planner_for(config: EvaluateConfig):
    """The configured planner, built once per process."""
    key = json.dumps([config.planner, config.options()], sort_keys=True, default=str)
    if key not in _PLANNER_CACHE:
        _PLANNER_CACHE[key] = make_planner(config.planner, **config.options())
    return _PLANNER_CACHE[key]


def run_trial(config: EvaluateConfig, seed: int, saved: Arena | None) -> EpisodeLog:
    """Fly one trial (in this process or a worker)."""
    arena = config.arena_for(seed, saved)
    return run_episode(planner_for(config), arena, seed, config.platform, config.episode)


def _holds_trials(out: Path) -> bool:
    """Whether ``out`` holds a finished trial or a summary (what --overwrite would lose)."""
    jsonl = out / "trials.jsonl"
    return ((out / "summary.json").exists() or (jsonl.exists() and jsonl.stat().st_size > 0)
            or any((out / "trials").glob("*.npz")))


def _prepare_out(config: EvaluateConfig) -> tuple[Path, set[int]]:
    """Create or check the output directory; returns it and the seeds already done."""
    out = Path(config.out)
    existing = [name for name in RESULT_FILES if (out / name).exists()]
    if existing and not _holds_trials(out):
        existing = []  # a run that failed before its first trial: nothing to keep
    if existing and not (config.overwrite or config.resume):
        raise ConfigError(f"{out} already holds results ({', '.join(existing)}); pass "
                          f"--overwrite to replace them or --resume to complete them")
    if config.overwrite:
        for name in existing:
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    (out / "trials").mkdir(parents=True, exist_ok=True)
    config_path = out / "config.json"
    fingerprint = config.fingerprint()
    if config.resume and config_path.exists():
        previous = json.loads(config_path.read_text())
        if previous != fingerprint:
            changed = sorted(k for k in previous if previous.get(k) != fingerprint.get(k))
            raise ConfigError(f"{out} was evaluated with other settings ({', '.join(changed)}); "
                              f"use another --out or --overwrite")
    config_path.write_text(json.dumps(fingerprint, indent=1) + "\n")
    done = set()
    jsonl = out / "trials.jsonl"
    if config.resume and jsonl.exists():
        for line in jsonl.read_text().splitlines():
            try:
                seed = json.loads(line)["seed"]
                EpisodeLog.load_npz(out / "trials" / f"{seed}.npz")
            except (ValueError, KeyError, TypeError):
                continue  # a torn last line or a missing log: that trial runs again
            done.add(seed)
    return out, done


def _record(out: Path, log: EpisodeLog) -> None:
    """Persist one finished trial: the arrays first, then its line."""
    log.save_npz(out / "trials" / f"{log.seed}.npz")
    with open(out / "trials.jsonl", "a") as f:
        f.write(json.dumps(log.summary()) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _execute(config: EvaluateConfig, seeds: list[int], saved: Arena | None, out: Path) -> None:
    from tqdm import tqdm

    jobs = [(config, seed, saved) for seed in seeds]
    results = map_unordered(run_trial, jobs, config.workers, config.executor,
                            config.ray_address)
    with closing(results), tqdm(total=len(seeds), desc=f"{config.planner} @ {config.arena}",
                                unit="trial", disable=not config.progress) as bar:
        for log in results:
            _record(out, log)
            bar.update()


def evaluate(config: EvaluateConfig) -> EvaluationResult:
    """Run (or complete, with ``resume``) a Monte Carlo evaluation and write its outputs."""
    from pilot.eval.report import plot_profiles, plot_trajectories, write_table

    saved = Arena.load(config.arena) if config.arena_is_file else None
    if saved is not None and saved.platform != config.platform:
        raise ConfigError(f"{config.arena} is a {saved.platform} arena, not "
                          f"{config.platform}")
    # everything is checked before a file is touched: the planner, its options and its
    # checkpoint, the arena, the vehicle and the episode settings (a first trial's start)
    start = Episode(config.arena_for(config.seed, saved), config.seed, config.platform,
                    config.episode)
    planner_for(config).reset(start.context())
    out, done = _prepare_out(config)
    seeds = [config.seed + i for i in range(config.trials)]
    _execute(config, [s for s in seeds if s not in done], saved, out)

    logs = [EpisodeLog.load_npz(out / "trials" / f"{s}.npz") for s in seeds]
    lines = "".join(json.dumps(log.summary()) + "\n" for log in logs)
    tmp = out / "trials.jsonl.tmp"
    tmp.write_text(lines)
    os.replace(tmp, out / "trials.jsonl")  # now in seed order
    summary = {"planner": config.planner, "platform": config.platform, "arena": config.arena,
               "trials": config.trials, "seed": config.seed, **summarize(logs)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    write_table([summary], out / "table.md")
    first = config.arena_for(seeds[0], saved)
    plot_trajectories(first, logs, out / "trajectories.png")
    vehicle = make_vehicle(config.platform, **config.episode.vehicle)
    plot_profiles(next((log for log in logs if log.success), logs[0]), vehicle,
                  out / "profiles.png")
    return EvaluationResult(summary, logs, out)
