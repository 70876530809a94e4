"""Monte Carlo evaluation: ``pilot evaluate`` as an importable function.

Trial ``i`` uses seed ``seed + i`` for the arena (a named arena is regenerated from it; a
saved arena file stays as it is) and for the sensor noise. Trials are independent, so the
results are the same for any number of workers or executor. Output directory::

    config.json          the resolved evaluation config (checked on --resume)
    trials/<seed>.npz    each trial's arrays (EpisodeLog.save_npz), written atomically
    bags/<seed>.mcap     with ``record``: each trial as a ROS 2 bag (pilot.ros2.bag)
    trials.jsonl         one line per finished trial (appended as trials finish)
    summary.json         the metrics (pilot.eval.metrics.summarize) and outcome counts
    table.md             the paper's table layout
    trajectories.png     top view with every trial's path
    profiles.png         speed and acceleration over time of one trial, with the limits
                         (neither PNG with ``figures=False``)

An interrupted run keeps every finished trial; ``resume=True`` runs only the missing ones.

``config.json`` records the settings that change the results, with every path resolved
(``out``, a scene file, a checkpoint) and a scene or checkpoint file's content hash
(``arena_sha256``, ``checkpoint_sha256``) beside its path. ``--resume`` compares content,
not spelling: the same directory spelled ``./d/`` or absolute resumes, and so does a moved
but unchanged scene file; an edited scene or checkpoint is refused with one line, as is any
other changed setting (the line names each one, old → new); ``out`` itself is not compared.
On resume a trial whose ``trials/<seed>.npz`` cannot be read back (truncated, corrupt, for
another seed) is flown again, the unreadable file kept beside it as
``<seed>.npz.corrupt``.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pilot.domain import MAX_SEED, bounded, check_domains
from pilot.errors import ConfigError, require_ros2
from pilot.eval.metrics import summarize
from pilot.eval.records import SUMMARY_VERSION
from pilot.parallel import EXECUTORS, check_ray_address, map_unordered
from pilot.planners import make as make_planner
from pilot.sim.conditions import Conditions
from pilot.sim.episode import Episode, EpisodeConfig, run_episode, typed_options
from pilot.sim.log import EpisodeLog
from pilot.validation import check_choice, check_counts, check_out_dir, coerce_options, fingerprint
from pilot.vehicles import make_vehicle
from pilot.world import PLATFORMS, Arena, make_arena

RESULT_FILES = ("config.json", "trials.jsonl", "trials", "bags", "summary.json", "table.md",
                "trajectories.png", "profiles.png")
# settings that do not change the results, so a resumed run may differ in them
RUN_ONLY = ("workers", "executor", "ray_address", "overwrite", "resume", "progress",
            "figures")
#: recorded in config.json (resolved) but not compared on --resume: where the run lives
NOT_COMPARED = ("out",)
#: settings an older pilot did not record, with the value its runs flew
ADDED_SINCE = {"world_options": {}}
#: a path compared by the content hash recorded beside it, when both runs recorded one
HASHED_PATHS = {"arena": "arena_sha256", "checkpoint": "checkpoint_sha256"}
#: the most trials of one evaluation: a run must end (the paper flies 100 a cell)
MAX_TRIALS = 1_000_000
#: the most worker processes any machine here has
MAX_WORKERS = 1024


@dataclass(frozen=True)
class EvaluateConfig:
    """One Monte Carlo evaluation. ``arena`` is a name or the path of an arena JSON file."""

    planner: str
    platform: str = "quadrotor"
    arena: str = "dense"
    trials: int = bounded(100, ge=1, le=MAX_TRIALS, kind="computational",
                          note="a run must end; the paper flies 100 a cell")
    seed: int = bounded(1000, ge=0, le=MAX_SEED, kind="definition")
    workers: int = bounded(1, ge=1, le=MAX_WORKERS, unit="processes", kind="computational",
                           note="no machine here has more cores")
    out: str = "out/evaluate"
    planner_options: dict[str, Any] = field(default_factory=dict)
    #: the flight conditions (:class:`pilot.sim.conditions.Conditions` fields); empty: calm
    world_options: dict[str, Any] = field(default_factory=dict)
    checkpoint: str | None = None
    executor: str = "process"
    ray_address: str | None = None
    overwrite: bool = False
    resume: bool = False
    progress: bool = True
    record: bool = False
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    figures: bool = True  # the two PNGs (about 1 s a run); pilot paper draws its own

    def __post_init__(self) -> None:
        check_choice(self.platform, PLATFORMS, "platform")
        check_choice(self.executor, EXECUTORS, "executor")
        check_domains(self)
        check_counts(self, ("trials", "workers"))  # the types (check_domains: the ranges)
        check_counts(self, ("seed",), minimum=0)
        if self.overwrite and self.resume:
            raise ConfigError("choose one of overwrite and resume")
        if self.ray_address is not None and self.executor != "ray":
            raise ConfigError(f"--ray-address {self.ray_address} needs --executor ray")
        if not isinstance(self.out, str) or not self.out.strip():
            raise ConfigError(f"out must be a directory path, got {self.out!r}")
        typed_options(self)
        if not isinstance(self.world_options, dict):
            raise ConfigError(f"world_options must be a mapping, got "
                              f"{self.world_options!r:.60}")
        object.__setattr__(self, "world_options", coerce_options(
            Conditions, self.world_options, "the world"))
        self.conditions  # noqa: B018 (builds them: a bad combination fails here)

    @property
    def conditions(self) -> Conditions:
        return Conditions(**self.world_options)

    @property
    def arena_is_file(self) -> bool:
        return self.arena.lower().endswith(".json")

    def options(self) -> dict[str, Any]:
        options = dict(self.planner_options)
        if self.checkpoint is not None:
            options["checkpoint"] = self.checkpoint
        return options

    def arena_for(self, seed: int, saved: Arena | None = None) -> Arena:
        return saved if saved is not None else make_arena(self.platform, self.arena, seed)

    def fingerprint(self, arena_sha256: str | None = None) -> dict[str, Any]:
        """What the output records and a resumed run must match: the settings, paths
        resolved, a scene file's sha256 (``arena_sha256`` when the caller has it from the
        bytes it loaded, else read here) and a checkpoint file's."""
        d = fingerprint(self, RUN_ONLY)
        d["out"] = str(Path(self.out).resolve())
        if self.arena_is_file:
            d["arena"] = str(Path(self.arena).resolve())
            d["arena_sha256"] = arena_sha256 or file_sha256(self.arena, "arena file")
        checkpoint = self.options().get("checkpoint")
        if isinstance(checkpoint, str):
            for holder in (d, d["planner_options"]):  # --checkpoint or a planner option
                if isinstance(holder.get("checkpoint"), str):
                    holder["checkpoint"] = str(Path(holder["checkpoint"]).resolve())
            if Path(checkpoint).is_file():
                d["checkpoint_sha256"] = file_sha256(checkpoint, "checkpoint")
        return d


def file_sha256(path: str | Path, what: str) -> str:
    """The sha256 (hex) of a file's content, or one ConfigError naming it."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    except OSError as err:
        raise ConfigError(f"{path}: cannot read the {what} ({err.strerror or err})") from None
    return digest.hexdigest()


def _short(value: Any) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 40 else text[:37] + "..."


def settings_changed(previous: Any, current: dict[str, Any]) -> str | None:
    """Why a run recorded as ``previous`` (its config.json) cannot be resumed with
    ``current``, in words, or None when it can: every compared key equal, a hashed path
    compared by its hash, ``out`` not compared; a config.json of an older pilot (no hash)
    has its paths compared resolved."""
    if not isinstance(previous, dict):
        return "its config.json is not a settings object"
    prev, cur = dict(previous), dict(current)
    for key in NOT_COMPARED:
        prev.pop(key, None), cur.pop(key, None)
    for key in ADDED_SINCE:  # not recorded by an older pilot: its default then
        if key not in prev and cur.get(key) == ADDED_SINCE[key]:
            cur.pop(key)
    for path_key, hash_key in HASHED_PATHS.items():
        if hash_key in prev and hash_key in cur:
            prev.pop(path_key, None), cur.pop(path_key, None)
            if prev[hash_key] != cur[hash_key]:
                what = "scene file" if path_key == "arena" else "checkpoint"
                return (f"the {what} {current.get(path_key)} changed since (sha256 "
                        f"{str(prev[hash_key])[:12]}… then, {str(cur[hash_key])[:12]}… now)")
            continue
        prev.pop(hash_key, None), cur.pop(hash_key, None)  # a file then or now, not both:
        if isinstance(prev.get(path_key), str) and isinstance(cur.get(path_key), str) and \
                Path(prev[path_key]).resolve() == Path(cur[path_key]).resolve():
            prev[path_key] = cur[path_key]  # the path itself decides (an older config.json)
    changed = sorted(k for k in prev.keys() | cur.keys() if prev.get(k) != cur.get(k))
    if not changed:
        return None
    return "other settings (" + "; ".join(
        f"{k}: {_short(prev.get(k))} then, {_short(cur.get(k))} now" for k in changed) + ")"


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
    """Fly one trial (in this process or a worker); with ``record``, also write its bag
    (the recorder returns the planner's plans untouched: the log is the same)."""
    arena = config.arena_for(seed, saved)
    if not config.record:
        return run_episode(planner_for(config), arena, seed, config.platform, config.episode,
                           config.conditions)
    from pilot.ros2.bag import FlightRecorder, write_bag

    recorder = FlightRecorder(planner_for(config))
    log = run_episode(recorder, arena, seed, config.platform, config.episode,
                      config.conditions)
    bags = Path(config.out) / "bags"
    bags.mkdir(exist_ok=True)
    world = config.conditions
    write_bag(bags / f"{seed}.mcap", recorder.steps, list(arena.obstacles),
              recorder.goal_w, world.odometry_noise_m, world.odometry_noise_mps)
    return log


def _holds_trials(out: Path) -> bool:
    """Whether ``out`` holds a finished trial or a summary (what --overwrite would lose)."""
    jsonl = out / "trials.jsonl"
    return ((out / "summary.json").exists() or (jsonl.exists() and jsonl.stat().st_size > 0)
            or any((out / "trials").glob("*.npz")))


def _prepare_out(config: EvaluateConfig, arena_sha256: str | None = None
                 ) -> tuple[Path, set[int]]:
    """Create or check the output directory; returns it and the seeds already done."""
    out = check_out_dir(config.out, RESULT_FILES, "an evaluation", overwrite=False,
                        same=True)  # foreign files: refused; another run: below
    existing = [name for name in RESULT_FILES if (out / name).exists()]
    if existing and not _holds_trials(out):
        existing = []  # a run that failed before its first trial: nothing to keep
    if existing and not (config.overwrite or config.resume):
        raise ConfigError(f"{out} already holds results ({', '.join(existing)}); pass "
                          f"--overwrite to replace them or --resume to complete them")
    config_path = out / "config.json"
    fingerprint = config.fingerprint(arena_sha256)
    if config.resume and config_path.exists():
        try:
            previous = json.loads(config_path.read_text())
        except (OSError, ValueError) as err:
            raise ConfigError(f"{config_path}: not a readable evaluation config ({err}); use "
                              f"another --out or --overwrite") from None
        why = settings_changed(previous, fingerprint)
        if why is not None:
            raise ConfigError(f"{out} was evaluated with {why}; use another --out or "
                              f"--overwrite")
    if config.overwrite:
        for name in existing:
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    (out / "trials").mkdir(parents=True, exist_ok=True)
    tmp = out / "config.json.tmp"
    tmp.write_text(json.dumps(fingerprint, indent=1) + "\n")
    os.replace(tmp, config_path)
    done = set()
    jsonl = out / "trials.jsonl"
    if config.resume and jsonl.exists():
        for line in jsonl.read_text(errors="replace").splitlines():
            try:
                seed = json.loads(line)["seed"]
            except (ValueError, KeyError, TypeError):
                continue  # a torn last line: that trial runs again
            if isinstance(seed, bool) or not isinstance(seed, int) or seed in done:
                continue
            npz = out / "trials" / f"{seed}.npz"
            if not npz.exists():
                continue  # a line without its log: that trial runs again
            try:
                if EpisodeLog.load_npz(npz).seed != seed:
                    raise ValueError(f"{npz} holds another trial")
            except Exception:  # truncated, corrupt (any zip or npy error), another seed
                os.replace(npz, npz.with_name(npz.name + ".corrupt"))  # kept, not lost
                continue
            done.add(seed)
    return out, done


def record_trial(out: Path, log: EpisodeLog) -> None:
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
            record_trial(out, log)
            bar.update()


@dataclass(frozen=True)
class Prepared:
    """An evaluation checked and its directory ready: ``seeds`` all its trials', ``missing``
    those still to fly (``record_trial`` each, then :func:`conclude`)."""

    config: EvaluateConfig
    out: Path
    saved: Arena | None
    seeds: list[int]
    missing: list[int]


def prepare(config: EvaluateConfig) -> Prepared:
    """Check everything (the planner, its options and checkpoint, the arena, the vehicle,
    the episode settings: a first trial's start) before a file is touched, then create or
    check the output directory."""
    out = Path(config.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: the output directory is a file")
    above = next((p for p in out.absolute().parents if p.exists()), None)
    if above is not None and not above.is_dir():
        raise ConfigError(f"{out}: cannot create the output directory, {above} is a file")
    if config.executor == "ray":
        check_ray_address(config.ray_address)  # an unreachable cluster: one line, now
    if config.record:
        require_ros2("--record")
    saved, arena_sha256 = (Arena.load_with_digest(config.arena) if config.arena_is_file
                           else (None, None))
    if saved is not None and saved.platform != config.platform:
        raise ConfigError(f"{config.arena}: a {saved.platform} arena, not {config.platform} "
                          f"(pass --platform {saved.platform})")
    start = Episode(config.arena_for(config.seed, saved), config.seed, config.platform,
                    config.episode)
    planner_for(config).reset(start.context())
    out, done = _prepare_out(config, arena_sha256)
    seeds = [config.seed + i for i in range(config.trials)]
    return Prepared(config, out, saved, seeds, [s for s in seeds if s not in done])


def conclude(prepared: Prepared) -> EvaluationResult:
    """Once every trial is recorded: the trial lines in seed order, the summary, the table
    and (``figures``) the figures."""
    from pilot.eval.report import plot_profiles, plot_trajectories, write_table

    config, out, seeds = prepared.config, prepared.out, prepared.seeds
    logs = [EpisodeLog.load_npz(out / "trials" / f"{s}.npz") for s in seeds]
    lines = "".join(json.dumps(log.summary()) + "\n" for log in logs)
    tmp = out / "trials.jsonl.tmp"
    tmp.write_text(lines)
    os.replace(tmp, out / "trials.jsonl")  # now in seed order
    summary = {"schema_version": SUMMARY_VERSION, "planner": config.planner,
               "platform": config.platform, "arena": config.arena,
               "trials": config.trials, "seed": config.seed, **summarize(logs)}
    if config.world_options:
        summary["world"] = config.world_options
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    write_table([summary], out / "table.md")
    if config.figures:
        plot_trajectories(config.arena_for(seeds[0], prepared.saved), logs,
                          out / "trajectories.png")
        vehicle = make_vehicle(config.platform, **config.episode.vehicle)
        plot_profiles(next((log for log in logs if log.success), logs[0]), vehicle,
                      out / "profiles.png")
    return EvaluationResult(summary, logs, out)


def evaluate(config: EvaluateConfig) -> EvaluationResult:
    """Run (or complete, with ``resume``) a Monte Carlo evaluation and write its outputs."""
    prepared = prepare(config)
    _execute(config, prepared.missing, prepared.saved, prepared.out)
    return conclude(prepared)
