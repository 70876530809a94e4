"""``pilot dagger``: DAgger (Ross, Gordon and Bagnell, 2011) with the privileged expert as
the labeller.

Round r = 1 … R flies ``episodes`` training scenes with the policy of round r − 1 (round 0:
``init``, the student trained on the expert's demonstrations ``data``), mixed with the
expert at every planning step: with probability β_r = ``beta`` ** r the vehicle flies the
expert's plan, else the student's (Ross et al.'s π_r = β_r π* + (1 − β_r) π̂_r; β = 0 flies
the student alone). At every state the vehicle visits the expert plans from that state
(:meth:`pilot.expert.mpc.MPCExpert.label`: the observed velocity and acceleration, no warm
start from a plan it never flew, its guide searched again when the vehicle has left it),
and that plan and its constraints are the step's label. The round's episodes are appended
to ``<out>/dagger.zarr``; then round r's student is trained on the aggregate — ``data``
plus every DAgger episode so far — warm-started from round r − 1's, for ``epochs`` epochs.

Episode i of the run (round ``i // episodes + 1``: the round of an episode is its index in
the store divided by ``episodes``, which the store's config records) flies
``make_arena(platform, arena, seed + i)`` with sensor-noise seed ``seed + i``; the
expert/student coin of each step is drawn from that episode's own stream. Episodes are
committed in order, so one config gives one byte-identical store whatever the worker count.
All DAgger episodes are kept for training whatever their outcome (a crash's states are the
ones the student most needs labels for); the expert's fallback steps are left out of the
loss as in every store.

``<out>`` holds ``config.json`` (what a resumed run must match), ``dagger.zarr`` and its
``dagger.log``, ``round-<r>/`` (a training run: ``model.safetensors``, ``history.jsonl``,
TensorBoard; and ``model.onnx``, what round r + 1 flies), ``rounds.jsonl`` (one line per
finished round: its SR, held-out SR and wall times; ``resumed`` true where the round was
begun by an earlier process, whose times are then this process's share only) and ``tb/``
(curves across rounds). Running
the same command again resumes: a finished round (a line in ``rounds.jsonl``) is never
redone or rewritten; a round killed while flying continues after its last committed
episode, one killed while training from its last finished epoch. A larger ``rounds``
extends a finished run.

After each round its student flies ``eval_episodes`` held-out scenes of the same family
(seeds ``eval_seed + j``, never flown for data) alone: the round's held-out SR.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Sequence
from contextlib import closing
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from pilot.data.schema import OUTCOMES, Demonstration
from pilot.data.store import DemoStore
from pilot.domain import MAX_SEED, bounded, check_domains
from pilot.errors import ConfigError
from pilot.parallel import EXECUTORS, map_unordered
from pilot.policy.config import MAX_EPOCHS, TrainConfig
from pilot.rollout.collect import (
    MAX_EPISODES,
    MAX_SLOTS,
    MAX_WORKERS,
    cached_planner,
    in_order,
    settings_content,
)
from pilot.rollout.record import StepRecorder, timed_plan
from pilot.sim.episode import Episode, EpisodeConfig, run_episode, typed_options
from pilot.validation import apply_sets, check_choice, check_counts, coerce_options, read_config
from pilot.world import PLATFORMS, make_arena

# settings that do not change the store or the rounds' students
RUN_ONLY = ("rounds", "select", "workers", "executor", "ray_address", "progress", "out")
SELECT = ("best_held_out", "last")
#: the most rounds of one run: each flies its episodes and trains a student (hours on CPUs)
MAX_ROUNDS = 100
#: how DAgger flies its students: without the depth guard, whatever the planner's default,
#: so a round visits the states the network itself leads to (and the shipped recipes, made
#: before the guard, replay as they were made)
PUPIL_OPTIONS = {"guard": False}


@dataclass(frozen=True)
class DaggerConfig:
    """One DAgger run (``pilot dagger --config FILE.yaml``).

    Attributes:
        data: the expert's demonstration stores (``pilot collect``), round 0 of the aggregate.
        init: round 0's student, a ``.safetensors`` checkpoint trained on ``data``.
        train: the training config whose hyper-parameters every round uses: a YAML file, or
            the config itself (a :class:`~pilot.policy.config.TrainConfig` or its mapping,
            as a ``pilot make`` recipe gives it); its ``dataset``, ``out`` and ``init`` are
            set per round, its ``epochs`` by ``epochs``.
        out: the run directory.
        platform, arena: the training scenes flown (``varied``: the varied family).
        rounds: R, rounds to run (a larger value extends a finished run).
        episodes: episodes flown per round.
        epochs: training epochs per round (warm start), on a cosine schedule of their own.
        learning_rate: per-round learning rate; None: the training config's.
        beta: β_r = beta ** r, the share of steps flown by the expert in round r.
        seed: episode i flies the scene and sensor noise of seed ``seed + i``.
        eval_episodes, eval_seed: the held-out scenes flown by each round's student alone
            (round 0's too, once, before round 1).
        select: which round's student is the run's result (``chosen.json``):
            ``best_held_out`` (the highest held-out SR, the earliest on a tie; round 0
            included) or ``last``.
        planner, planner_options: the labeller (the expert) and its options.
        slots: K, obstacle half-spaces kept per sample time.
        workers, executor, ray_address, progress: as ``pilot collect``.
        episode: how episodes are flown (sensor noise on by default).
    """

    data: list[str]
    init: str
    train: str | TrainConfig
    out: str = "runs/dagger"
    platform: str = "quadrotor"
    arena: str = "varied"
    rounds: int = bounded(3, ge=1, le=MAX_ROUNDS, kind="computational",
                          note="each round flies its episodes and trains a student: a run "
                               "of more cannot end")
    episodes: int = bounded(100, ge=1, le=MAX_EPISODES, unit="episodes a round",
                            kind="computational",
                            note="each episode adds megabytes of depth frames to the store")
    epochs: int = bounded(3, ge=1, le=MAX_EPOCHS, unit="epochs a round", kind="computational",
                          note="a round must end: the training config's bound")
    learning_rate: float | None = bounded(None, gt=0, le=1, kind="computational",
                                          note="Adam's step: beyond 1 training diverges")
    beta: float = bounded(0.5, ge=0, le=1, kind="definition")
    seed: int = bounded(100_000, ge=0, le=MAX_SEED, kind="definition")
    eval_episodes: int = bounded(20, ge=0, le=MAX_EPISODES, unit="episodes a round",
                                 kind="computational",
                                 note="each round's student flies them all; 0: none")
    eval_seed: int = bounded(900_000, ge=0, le=MAX_SEED, kind="definition")
    select: str = "best_held_out"
    planner: str = "expert"
    planner_options: dict[str, Any] = field(default_factory=dict)
    slots: int = bounded(10, ge=1, le=MAX_SLOTS, unit="half-spaces", kind="computational",
                         note="each step stores H × K half-spaces: 15 × 256 × 4 floats "
                              "are 60 kB")
    workers: int = bounded(1, ge=1, le=MAX_WORKERS, unit="processes", kind="computational",
                           note="no machine here has more cores")
    executor: str = "process"
    ray_address: str | None = None
    progress: bool = True
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)

    def __post_init__(self) -> None:
        check_choice(self.platform, PLATFORMS, "platform")
        check_choice(self.executor, EXECUTORS, "executor")
        check_choice(self.select, SELECT, "select")
        check_domains(self)
        if self.planner != "expert":
            raise ConfigError(f"planner: DAgger's labeller is the privileged expert, got "
                              f"{self.planner!r}")
        if not (isinstance(self.data, list) and self.data
                and all(isinstance(d, str) and d for d in self.data)):
            raise ConfigError(f"data must be a list of store paths, got {self.data!r}")
        if isinstance(self.train, dict):
            object.__setattr__(self, "train", TrainConfig.from_dict(self.train, "train"))
        if isinstance(self.episode, dict):
            object.__setattr__(self, "episode", EpisodeConfig(**coerce_options(
                EpisodeConfig, self.episode, "episode")))
        for name in ("init", "train"):
            value = getattr(self, name)
            if not (isinstance(value, str) and value) and not isinstance(value, TrainConfig):
                raise ConfigError(f"{name} must be a path, got {value!r}")
        # the types (check_domains checked the ranges)
        check_counts(self, ("rounds", "episodes", "epochs", "slots", "workers"))
        check_counts(self, ("seed", "eval_seed", "eval_episodes"), minimum=0)
        if isinstance(self.beta, bool) or not isinstance(self.beta, (int, float)):
            raise ConfigError(f"beta must be a number in [0, 1], got {self.beta!r}")
        if self.learning_rate is not None and (isinstance(self.learning_rate, bool) or
                                               not isinstance(self.learning_rate, (int, float))):
            raise ConfigError(f"learning_rate must be a number, got {self.learning_rate!r}")
        typed_options(self)
        make_arena(self.platform, self.arena, self.seed)

    def train_config(self) -> TrainConfig:
        """The training config every round starts from (``train``, read)."""
        return self.train if isinstance(self.train, TrainConfig) else TrainConfig.load(self.train)

    def beta_of(self, round_: int) -> float:
        """β_r, the expert's share of the steps flown in round ``round_`` (1-based)."""
        return float(self.beta) ** round_

    def fingerprint(self) -> dict[str, Any]:
        """What the store records and a resumed run must match: the settings, the training
        config's content (less what each round sets), the init checkpoint's sha256 and the
        data stores' committed episode and step counts."""
        from pilot.validation import fingerprint

        out = fingerprint(self, RUN_ONLY)
        init_sha256 = _sha256(Path(self.init))  # the first error: the init, the data, the
        data = [[s.committed.episodes, s.committed.steps] for s in map(DemoStore, self.data)]
        train = self.train_config().to_dict()  # then the training config
        for key in ("dataset", "out", "init", "epochs", "learning_rate"):  # set per round
            train.pop(key)
        out["train_config"] = train
        out["init_sha256"] = init_sha256
        out["data_committed"] = data
        return out

    @classmethod
    def load(cls, path: str | Path, sets: Sequence[str] = (), **overrides) -> DaggerConfig:
        """Read a YAML DAgger config; ``overrides`` (not None) replace its fields, then
        ``sets`` (dotted ``NAME=VALUE``, :func:`pilot.validation.apply_sets`) set fields."""
        data = read_config(path, "DAgger config", set(cls.__dataclass_fields__), overrides)
        return cls.from_dict(apply_sets(cls, data, sets, "DAgger config"), str(path))

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "DAgger config") -> DaggerConfig:
        """A config from its fields as a file holds them; one ConfigError naming ``where``."""
        try:
            return cls(**data)
        except (TypeError, ConfigError) as err:  # an unknown field; a bad value
            raise ConfigError(f"{where}: {err}") from None


def _sha256(path: Path) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as err:
        raise ConfigError(f"{path}: cannot read ({err.strerror or err})") from None


def _variant(config: DaggerConfig) -> str:
    """The student's variant (``pilot``, ``pilot-s``, …), read from ``init``: every round
    trains the same one, and the planner of that name flies it."""
    from pilot.policy.checkpoint import read_policy_config

    return read_policy_config(config.init).variant


def _train_config(config: DaggerConfig, round_: int):
    """The training config of round ``round_``: the aggregate, warm-started from the round
    before, the expert's stores filtered as the training config says, DAgger's not."""
    out = Path(config.out)
    previous = config.init if round_ == 1 else str(
        out / f"round-{round_ - 1}" / "model.safetensors")
    base = config.train_config()
    rate = {} if config.learning_rate is None else {"learning_rate": config.learning_rate}
    return replace(base, epochs=config.epochs, dataset=[*config.data, str(out / "dagger.zarr")],
                   out=str(out / f"round-{round_}"), init=previous,
                   success_only=[base.success_only] * len(config.data) + [False], **rate)


def dagger_episode(config: DaggerConfig, index: int, student: str, variant: str
                   ) -> Demonstration:
    """Fly episode ``index`` with the ONNX student ``student`` (a ``variant`` model, the
    planner of that name) mixed with the expert, each step labelled by the expert (in this
    process or a worker)."""
    seed = config.seed + index
    beta = config.beta_of(index // config.episodes + 1)
    arena = make_arena(config.platform, config.arena, seed)
    expert = cached_planner(config.planner, config.planner_options)
    pupil = cached_planner(variant, PUPIL_OPTIONS | {"checkpoint": student})
    episode = Episode(arena, seed, config=config.episode)
    observation = episode.reset()
    expert.reset(episode.context())
    pupil.reset(episode.context())
    recorder = StepRecorder(episode, seed, config.slots)
    coin = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
    expert_s = 0.0
    while observation is not None:
        started = time.perf_counter()
        label = expert.label(observation, arena)
        expert_s += time.perf_counter() - started
        recorder.add(observation, label, config.planner)
        own = timed_plan(pupil, observation, arena)
        observation = episode.advance(label if coin.random() < beta else own)
    return recorder.demonstration(arena, expert_s)


def held_out_episode(config: DaggerConfig, index: int, student: str, variant: str) -> str:
    """The outcome of the ONNX ``variant`` student alone in held-out scene ``index``."""
    seed = config.eval_seed + index
    arena = make_arena(config.platform, config.arena, seed)
    planner = cached_planner(variant, PUPIL_OPTIONS | {"checkpoint": student})
    return run_episode(planner, arena, seed, config=config.episode).outcome


@dataclass
class DaggerResult:
    out: Path
    rounds: list[dict[str, Any]]  # one row per finished round (rounds.jsonl)
    chosen: dict[str, Any]  # chosen.json: the selected round and its checkpoint


def _rounds(out: Path) -> list[dict[str, Any]]:
    path = out / "rounds.jsonl"
    if not path.exists():
        return []
    try:
        return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    except json.JSONDecodeError as err:
        raise ConfigError(f"{path}: not a rounds log ({err}); use another --out") from None


def _check_run(out: Path, fingerprint: dict[str, Any]) -> None:
    """Refuse a run directory made with other settings."""
    path = out / "config.json"
    if path.exists():
        theirs = json.loads(path.read_text())
        if settings_content(theirs) != settings_content(fingerprint):
            changed = sorted(k for k in set(theirs) | set(fingerprint)
                             if theirs.get(k) != fingerprint.get(k))
            raise ConfigError(f"{out} holds a DAgger run with other settings "
                              f"({', '.join(changed)}); use another --out")
        return
    if out.exists() and any(out.iterdir()):
        raise ConfigError(f"{out} exists and is not a DAgger run; use another --out")
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(fingerprint, indent=1) + "\n")


def _fly_round(config: DaggerConfig, fingerprint: dict, round_: int, student: str
               ) -> dict[str, int]:
    """Fly (or finish flying) round ``round_`` into the store; its episodes, successes and
    whether an earlier process had flown some of them."""
    from tqdm import tqdm

    out = Path(config.out)
    first, last = (round_ - 1) * config.episodes, round_ * config.episodes
    store = DemoStore.resume(out / "dagger.zarr", fingerprint, last, settings_content)
    done = store.committed.episodes if store else 0
    if done < first:
        raise ConfigError(f"{out / 'dagger.zarr'} holds {done} episodes, fewer than the "
                          f"{first} of the rounds before {round_}; use another --out")
    variant = _variant(config)
    jobs = [(config, i, student, variant) for i in range(done, last)]
    results = map_unordered(dagger_episode, jobs, config.workers, config.executor,
                            config.ray_address)
    with closing(results), open(out / "dagger.log", "a") as log, \
            tqdm(total=config.episodes, initial=done - first, unit="episode",
                 desc=f"dagger round {round_}", disable=not config.progress) as bar:
        for index, demo in in_order(results, done, config.seed):  # commit in episode order
            if store is None:
                store = DemoStore.create(out / "dagger.zarr", fingerprint, demo)
            store.append(demo)
            log.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} round {round_} episode {index} "
                      f"seed {demo.seed} steps {demo.length} outcome {demo.outcome} expert "
                      f"{1e3 * demo.expert_s / demo.length:.2f} ms/step\n")
            log.flush()
            bar.update()
    outcomes = DemoStore(out / "dagger.zarr").read("episode_outcome")[first:last]
    return {"episodes": config.episodes,
            "successes": int(np.sum(outcomes == OUTCOMES.index("success"))),
            "resumed": done > first}


def _held_out_sr(config: DaggerConfig, student: str) -> float | None:
    if config.eval_episodes == 0:
        return None
    variant = _variant(config)
    jobs = [(config, j, student, variant) for j in range(config.eval_episodes)]
    with closing(map_unordered(held_out_episode, jobs, config.workers, config.executor,
                               config.ray_address)) as results:
        outcomes = list(results)
    return 100.0 * outcomes.count("success") / len(outcomes)


def dagger(config: DaggerConfig) -> DaggerResult:
    """Run (or resume, or extend) a DAgger run; one row per finished round."""
    from pilot.deploy.export import export_onnx
    from pilot.policy.checkpoint import load_checkpoint
    from pilot.policy.train import _writer, train

    out = Path(config.out)
    fingerprint = config.fingerprint()
    for store in config.data:  # everything it reads is checked before anything is written
        DemoStore(store).verify()
    load_checkpoint(config.init)
    _check_run(out, fingerprint)
    rows = _rounds(out)
    for row in rows:
        print(_round_line(row))
    writer = _writer(out) if len(rows) < config.rounds else None
    first = out / "round-0.onnx"
    if not first.exists():
        export_onnx(config.init, first.with_suffix(".partial.onnx")).replace(first)
    zero = _round_zero(config, out, first)
    for round_ in range(len(rows) + 1, config.rounds + 1):
        previous = first if round_ == 1 else out / f"round-{round_ - 1}" / "model.onnx"
        started = time.perf_counter()
        flown = _fly_round(config, fingerprint, round_, str(previous))
        fly_s = time.perf_counter() - started
        started = time.perf_counter()
        round_config = _train_config(config, round_)
        trained_before = (Path(round_config.out) / "history.jsonl").exists()
        result = train(round_config, resume=True, progress=config.progress)
        train_s = time.perf_counter() - started
        onnx = out / f"round-{round_}" / "model.onnx"
        export_onnx(result.checkpoint, onnx.with_suffix(".partial.onnx")).replace(onnx)
        started = time.perf_counter()
        held_out = _held_out_sr(config, str(onnx))
        last = result.history[-1] if result.history else {}
        row = {"round": round_, "beta": config.beta_of(round_),
               "episodes": flown["episodes"],
               "sr_flown": 100.0 * flown["successes"] / flown["episodes"],
               "sr_held_out": held_out, "fly_s": round(fly_s, 1),
               "train_s": round(train_s, 1),
               "eval_s": round(time.perf_counter() - started, 1),
               "steps_total": int(DemoStore(out / "dagger.zarr").committed.steps),
               "val_imitation": last.get("val_imitation"),
               "resumed": flown["resumed"] or trained_before}
        with open(out / "rounds.jsonl", "a") as f:  # the round's commit point
            f.write(json.dumps(row) + "\n")
        rows.append(row)
        print(_round_line(row))
        if writer:
            for key in ("sr_flown", "sr_held_out", "fly_s", "train_s", "val_imitation",
                        "steps_total"):
                if row[key] is not None:
                    writer.add_scalar(f"dagger/{key}", row[key], round_)
            writer.flush()
    if writer:
        writer.close()
    chosen = _choose(config, out, zero, rows)
    return DaggerResult(out, rows, chosen)


def _round_zero(config: DaggerConfig, out: Path, onnx: Path) -> dict[str, Any]:
    """Round 0's held-out SR (the init student's), measured once: ``round-0.json``."""
    path = out / "round-0.json"
    if path.exists():
        return json.loads(path.read_text())
    row = {"round": 0, "sr_held_out": _held_out_sr(config, str(onnx))}
    tmp = path.with_suffix(".partial")
    tmp.write_text(json.dumps(row) + "\n")
    tmp.replace(path)
    return row


def _choose(config: DaggerConfig, out: Path, zero: dict[str, Any],
            rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The round ``config.select`` names, written to ``chosen.json`` (it follows the rounds
    there are: a run extended by more rounds may choose another)."""
    candidates = [zero, *rows]
    if config.select == "last" or all(r["sr_held_out"] is None for r in candidates):
        pick = candidates[-1]
    else:  # the highest held-out SR, the earliest round on a tie
        pick = max(candidates, key=lambda r: (r["sr_held_out"] or -1.0, -r["round"]))
    r = pick["round"]
    checkpoint = config.init if r == 0 else str(out / f"round-{r}" / "model.safetensors")
    chosen = {"round": r, "select": config.select, "sr_held_out": pick["sr_held_out"],
              "checkpoint": checkpoint,
              "onnx": str(out / ("round-0.onnx" if r == 0 else f"round-{r}/model.onnx"))}
    path, text = out / "chosen.json", json.dumps(chosen, indent=1) + "\n"
    if not path.exists() or path.read_text() != text:  # a finished run writes nothing
        path.write_text(text)
    return chosen


def _round_line(row: dict[str, Any]) -> str:
    held = "—" if row["sr_held_out"] is None else f"{row['sr_held_out']:.0f} %"
    val = row.get("val_imitation")
    return (f"round {row['round']}: β {row['beta']:.3g}, SR {row['sr_flown']:.0f} % flown "
            f"({row['episodes']} episodes), {held} held out; fly {row['fly_s']:.0f} s, train "
            f"{row['train_s']:.0f} s, eval {row['eval_s']:.0f} s"
            + (" (resumed: this process's times)" if row.get("resumed") else "")
            + ("" if val is None or not math.isfinite(val) else f"; val imitation {val:.4f}"))
