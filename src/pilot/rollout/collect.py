"""``pilot collect``: fly the expert through training arenas and record demonstrations.

Episode ``i`` flies ``make_arena(platform, arena, seed + i)`` with sensor-noise seed
``seed + i`` (noise on, as the student will see it) and is committed to the store in
episode order, whatever the number of workers or the executor, so the store's bytes do not
depend on them. Re-running the same command on an existing store resumes after its last
committed episode; a larger ``--episodes`` extends it; any other change of settings is
refused. Episodes that end in a collision are kept and marked (``meta/episode_outcome``).

Settings are compared by content, not spelling: the output path is not part of them (``d.zarr``,
``./d.zarr``, ``d.zarr/``, its absolute path or a symlink to it are one store, whose log is
next to the resolved directory), and planner and vehicle options are compared with their
defaults filled in (``--planner-option obstacle_points=nearest``, the default, is the run
without it), as is the default goal tolerance.

Before an existing store is extended (or reported as complete) it is checked in full
(:meth:`~pilot.data.store.DemoStore.resume`; the guard ``pilot dataset check``, ``pilot
train`` and ``pilot dagger`` run too). A store that fails is refused with one line and left
as it is. An episode whose arrays hold a NaN or an infinity is never
committed: the run stops with one line naming its seed, the array and the step, keeping what
was committed. The expert does not produce one (its unused half-space slots are stored as
zeros), so such a value is a bug to report, not data to keep or patch.

Beside the store, ``<out>.log`` gets one line per committed episode (with timings, which
are not part of the store).
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable, Iterator
from contextlib import closing
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from pilot.data.schema import Demonstration
from pilot.data.store import DemoStore
from pilot.domain import MAX_SEED, bounded, check_domains
from pilot.errors import ConfigError, PilotError
from pilot.parallel import EXECUTORS, map_unordered
from pilot.planners import make as make_planner
from pilot.planners import planner_class
from pilot.rollout.record import record_demonstration
from pilot.sim.episode import GOAL_TOLERANCE_M, EpisodeConfig, typed_options
from pilot.validation import check_choice, check_counts, coerce_options, fingerprint
from pilot.vehicles import VEHICLES
from pilot.world import PLATFORMS, make_arena

# settings that do not change the store's contents
RUN_ONLY = ("episodes", "workers", "executor", "ray_address", "progress", "out")
#: the most episodes one store holds: each adds megabytes of depth frames
MAX_EPISODES = 100_000
#: the most worker processes any machine here has
MAX_WORKERS = 1024
#: K's bound: each step stores H × K half-spaces
MAX_SLOTS = 256


@dataclass(frozen=True)
class CollectConfig:
    """One collection run.

    Attributes:
        platform, arena: what to fly (``train`` is the randomised training arena).
        episodes: total episodes the store should hold when done.
        seed: episode ``i`` uses seed ``seed + i``.
        workers: processes (``executor="process"``); the store does not depend on it.
        out: the store's directory (``.zarr``).
        planner: the demonstrator (a planner that reports its constraints: ``expert``).
        planner_options: its options (e.g. ``{"obstacle_points": "all"}``).
        slots: K, obstacle half-spaces kept per sample time.
        perturb_mps: DART-style drift noise on the flown plan (m/s, σ per horizontal axis;
            0: fly the expert as it plans); see :func:`record_demonstration`.
        episode: how episodes are flown (sensor noise on by default).
    """

    platform: str = "quadrotor"
    arena: str = "train"
    episodes: int = bounded(400, ge=1, le=MAX_EPISODES, kind="computational",
                            note="each episode adds megabytes of depth frames to the store: "
                                 "10⁵ fill a large disk")
    seed: int = bounded(0, ge=0, le=MAX_SEED, kind="definition")
    workers: int = bounded(1, ge=1, le=MAX_WORKERS, unit="processes", kind="computational",
                           note="no machine here has more cores")
    out: str = "data/quadrotor.zarr"
    planner: str = "expert"
    planner_options: dict[str, Any] = field(default_factory=dict)
    slots: int = bounded(10, ge=1, le=MAX_SLOTS, unit="half-spaces", kind="computational",
                         note="each step stores H × K half-spaces: 15 × 256 × 4 floats "
                              "are 60 kB")
    perturb_mps: float = bounded(0.0, ge=0, le=20, unit="m/s",
                                 note="a σ of drift, 0: none; beyond the fastest vehicle's "
                                      "12 m/s it is no demonstration")
    executor: str = "process"
    ray_address: str | None = None
    progress: bool = True
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)

    def __post_init__(self) -> None:
        check_choice(self.platform, PLATFORMS, "platform")
        check_choice(self.executor, EXECUTORS, "executor")
        check_domains(self)
        check_counts(self, ("episodes", "workers", "slots"))  # the types (the domains: ranges)
        if isinstance(self.perturb_mps, bool) or not isinstance(self.perturb_mps, (int, float)):
            raise ConfigError(f"perturb_mps must be a number, got {self.perturb_mps!r}")
        typed_options(self)
        check_counts(self, ("seed",), minimum=0)

    def fingerprint(self) -> dict[str, Any]:
        """What the output records and a resumed run must match."""
        return fingerprint(self, RUN_ONLY)


def _filled(options_type: type, options: Any, what: str) -> Any:
    """``options`` with every field of ``options_type`` (the defaults filled in), as JSON
    data; ``options`` as they are when they do not build one."""
    try:
        built = options_type(**coerce_options(options_type, options, what))
    except (PilotError, TypeError, ValueError):
        return options
    return json.loads(json.dumps(asdict(built), default=str))


def settings_content(settings: dict[str, Any]) -> dict[str, Any]:
    """What a :meth:`CollectConfig.fingerprint` means, for comparing two runs: planner and
    vehicle options with their defaults filled in, the platform's default goal tolerance
    written out. Unknown names are left as they are (and so compare by spelling)."""
    out = json.loads(json.dumps(settings, default=str))
    if not isinstance(out.get("planner_options"), dict):
        return out
    try:
        options_type = planner_class(out["planner"]).options_type
    except (PilotError, KeyError, TypeError):
        pass
    else:
        out["planner_options"] = _filled(options_type, out["planner_options"],
                                         f"planner {out['planner']!r}")
    episode, platform = out.get("episode"), out.get("platform")
    if isinstance(episode, dict) and platform in VEHICLES:
        if isinstance(episode.get("vehicle"), dict):
            episode["vehicle"] = _filled(VEHICLES[platform][1], episode["vehicle"],
                                         f"{platform} vehicle")
        if not episode.get("goal_tolerance_m"):  # None or 0: the platform's default
            episode["goal_tolerance_m"] = GOAL_TOLERANCE_M[platform]
    return out


def log_path(out: str | Path) -> Path:
    """``<out>.log``, beside the resolved store directory (the same file whatever the
    spelling of ``out``)."""
    resolved = Path(out).resolve()
    if not resolved.name:
        raise ConfigError(f"--out {out} names no store directory")
    return resolved.with_suffix(".log")


@dataclass
class CollectResult:
    store: DemoStore
    collected: int  # episodes added by this run
    expert_s: float  # summed over this run's episodes (s)
    render_s: float
    physics_s: float
    steps: int  # steps added by this run


_PLANNERS: dict[str, Any] = {}


def cached_planner(name: str, options: dict[str, Any]) -> Any:
    """One planner per (name, options) per process: a worker builds each once."""
    key = json.dumps([name, options], sort_keys=True)
    if key not in _PLANNERS:
        _PLANNERS[key] = make_planner(name, **options)
    return _PLANNERS[key]


def in_order(results: Iterable[Demonstration], first: int, first_seed: int
             ) -> Iterator[tuple[int, Demonstration]]:
    """(index, episode) from index ``first`` on, in index order, from episodes that finish
    in any order (episode i has seed ``first_seed + i``)."""
    waiting: dict[int, Demonstration] = {}
    next_index = first
    for demo in results:
        waiting[demo.seed - first_seed] = demo
        while next_index in waiting:
            yield next_index, waiting.pop(next_index)
            next_index += 1


def collect_episode(config: CollectConfig, index: int) -> Demonstration:
    """Fly episode ``index`` (in this process or a worker)."""
    seed = config.seed + index
    arena = make_arena(config.platform, config.arena, seed)
    return record_demonstration(cached_planner(config.planner, config.planner_options),
                                arena, seed, config.episode, config.slots, config.perturb_mps)


def _log_line(index: int, demo: Demonstration) -> str:
    plans = max(demo.length, 1)
    return (f"{time.strftime('%Y-%m-%dT%H:%M:%S')} episode {index} seed {demo.seed} "
            f"arena {demo.arena} steps {demo.length} outcome {demo.outcome} fallbacks "
            f"{int(demo.steps['fallback'].sum())} expert {1e3 * demo.expert_s / plans:.2f} "
            f"ms/step render {1e3 * demo.render_s / plans:.2f} ms/step physics "
            f"{1e3 * demo.physics_s / plans:.2f} ms/step\n")


def collect(config: CollectConfig) -> CollectResult:
    """Collect (or resume collecting) demonstrations into ``config.out``."""
    from tqdm import tqdm

    make_planner(config.planner, **config.planner_options)  # fail fast on a bad name
    make_arena(config.platform, config.arena, config.seed)
    out = Path(config.out)
    fingerprint = config.fingerprint()
    store = DemoStore.resume(out, fingerprint, config.episodes, settings_content)
    done = store.committed.episodes if store else 0
    todo = list(range(done, config.episodes))
    result = CollectResult(store, 0, 0.0, 0.0, 0.0, 0)
    if not todo:
        return result
    log_file = log_path(out)
    log_file.parent.mkdir(parents=True, exist_ok=True)
    results = map_unordered(collect_episode, [(config, i) for i in todo], config.workers,
                            config.executor, config.ray_address)
    with closing(results), open(log_file, "a") as log, \
            tqdm(total=config.episodes, initial=done, desc=f"collect {config.arena}",
                 unit="episode", disable=not config.progress) as bar:
        for index, demo in in_order(results, todo[0], config.seed):  # commit in episode order
            if store is None:
                store = DemoStore.create(out, fingerprint, demo)
            store.append(demo)
            log.write(_log_line(index, demo))
            log.flush()
            result.collected += 1
            result.steps += demo.length
            result.expert_s += demo.expert_s
            result.render_s += demo.render_s
            result.physics_s += demo.physics_s
            bar.update()
    result.store = store
    return result
