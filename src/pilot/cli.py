"""The ``pilot`` command line: thin shells over importable functions.

The error boundary: every bad input — a mistyped argument, an unknown name, a malformed
option or config, a missing or corrupt file, a command that needs an extra that is not
installed — is one line ``pilot: error: …`` on stderr and exit status 2 (a usage block only
with ``--help``). An interrupt — Ctrl-C (SIGINT) or SIGTERM, to this process or its process
group — stops the command at once: one line ``pilot: interrupted; …`` on stderr saying what
is kept, and exit status 130 (:func:`stop_signals`).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import warnings
from collections.abc import Iterator, Sequence
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pilot import threads
from pilot.domain import MAX_SEED, Domain, Flag
from pilot.errors import ConfigError, PilotError, require_ros2, require_torch
from pilot.rollout.train_rl import RLConfig
from pilot.sim import EpisodeConfig
from pilot.world import PLATFORMS, Arena, make_arena


@dataclass(frozen=True)
class ArenaOutputs:
    """What ``pilot arena`` wrote."""

    arena: Arena
    arena_json: Path
    top_view_png: Path
    depth_png: Path


ARENA_FILES = ("arena.json", "top_view.png", "depth.png")


def write_arena(platform: str, name: str, seed: int, out_dir: str | Path,
                noise: bool = True, overwrite: bool = False) -> ArenaOutputs:
    """Generate an arena and write ``arena.json``, ``top_view.png`` and ``depth.png`` (the
    depth image from the start pose, looking at the goal; stereo noise seeded by ``seed``)
    into ``out_dir``: empty, absent, or holding the same arena (another needs
    ``overwrite``; other files are refused)."""
    from pilot.geometry.frames import look_at
    from pilot.sensors import DepthCamera
    from pilot.validation import check_out_dir
    from pilot.viz import plot_depth, plot_top_view

    arena = make_arena(platform, name, seed)
    held = Path(out_dir) / "arena.json"
    same = held.is_file() and held.read_text() == json.dumps(arena.to_dict(), indent=1) + "\n"
    out = check_out_dir(out_dir, ARENA_FILES, "an arena", overwrite, same)
    out.mkdir(parents=True, exist_ok=True)
    camera = DepthCamera.for_platform(platform)
    rng = np.random.default_rng(seed) if noise else None
    depth = camera.render(arena, arena.start, look_at(arena.goal - arena.start), rng)
    h, w = camera.shape
    title = (f"{platform}/{name} seed {seed}: depth at the start, facing the goal "
             f"({h}×{w}{', noise on' if noise else ''})")
    return ArenaOutputs(arena, arena.save(out / "arena.json"),
                        plot_top_view(arena, out / "top_view.png"),
                        plot_depth(depth, camera.max_range_m, out / "depth.png", title))


def _cmd_arena(args: argparse.Namespace) -> int:
    outputs = write_arena(args.platform, args.name, args.seed, args.out, noise=not args.no_noise,
                          overwrite=args.overwrite)
    print(f"{outputs.arena}: wrote {outputs.arena_json}, {outputs.top_view_png}, "
          f"{outputs.depth_png}")
    return 0


def parse_options(pairs: Sequence[str], flag: str) -> dict[str, str]:
    """``KEY=VALUE`` pairs to a dict of strings; the planner or vehicle coerces each value
    by its option's type (:func:`pilot.validation.coerce_options`)."""
    options: dict[str, str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"{flag} expects KEY=VALUE, got {pair!r}")
        if key in options:
            raise ConfigError(f"{flag} {key} is given twice")
        options[key] = value
    return options


#: the stop signals this process received while a command ran (see stop_signals)
_received: list[int] = []


def _on_stop_signal(signum: int, frame) -> None:
    first = not _received
    _received.append(signum)
    if first:  # a later one finds the command already stopping
        raise KeyboardInterrupt(signal.Signals(signum).name)


@contextmanager
def stop_signals() -> Iterator[None]:
    """While a command runs, SIGTERM stops it as Ctrl-C does: both raise KeyboardInterrupt
    in this process (whatever it computes: Python checks for signals between bytecodes, and
    the expert's QP re-raises the Ctrl-C that OSQP catches during a solve), and the pool
    that ``pilot.parallel.map_unordered`` unwinds terminates its workers; a second signal
    while the command stops is ignored. A signal that is ignored when ``main`` starts stays
    ignored; the previous handlers come back after the command."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be set in the main thread
        return
    defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
    previous = {sig: signal.getsignal(sig) for sig in defaults}
    _received.clear()
    for sig, default in defaults.items():
        if previous[sig] is default:
            signal.signal(sig, _on_stop_signal)
    try:
        with warnings.catch_warnings():
            # a stop signal between zarr creating a sync call's coroutines and running them
            # leaves them unawaited (`_runner`, `AsyncArray.resize`, ...; pilot has none of
            # its own); the store's commit protocol makes that harmless (`_interrupted`
            # quiets asyncio's "Task was destroyed" for the same cause)
            warnings.filterwarnings("ignore", "coroutine '.*' was never awaited",
                                    RuntimeWarning)
            yield
    finally:
        for sig, handler in previous.items():
            if handler is not None:
                signal.signal(sig, handler)


def _interrupted(err: BaseException, what_is_kept: str) -> int:
    """One line for a stop signal or a dead worker; exit status 130.

    An interrupt that lands in a zarr write leaves that write's task on zarr's I/O loop,
    which asyncio reports at exit ("Task was destroyed but it is pending!"); the store's
    commit protocol makes that harmless, so asyncio's errors are not shown from here on.
    """
    import logging

    logging.getLogger("asyncio").setLevel(logging.CRITICAL)
    signalled = isinstance(err, KeyboardInterrupt) or bool(_received)
    why = "interrupted" if signalled else "a worker died"
    print(f"pilot: {why}; {what_is_kept}", file=sys.stderr)
    return 130


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from pilot.eval.montecarlo import EvaluateConfig, evaluate

    config = EvaluateConfig(
        planner=args.planner, platform=args.platform, arena=args.arena, trials=args.trials,
        seed=args.seed, workers=args.workers, out=args.out,
        planner_options={**parse_options(args.planner_option, "--planner-option"),
                         **({"backend": args.backend} if args.backend else {})},
        checkpoint=args.checkpoint, executor=args.executor, ray_address=args.ray_address,
        overwrite=args.overwrite, resume=args.resume, progress=not args.no_progress,
        record=args.record,
        world_options=parse_options(args.world_option, "--world-option"),
        episode=EpisodeConfig(vehicle=parse_options(args.vehicle_option, "--vehicle-option")))
    try:
        result = evaluate(config)
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        return _interrupted(err, f"finished trials are kept in {args.out}; re-run with "
                                 f"--resume to complete them")
    s = result.summary
    print(f"{s['planner']} on {s['platform']}/{s['arena']}: SR {s['sr']:.0f} % over "
          f"{s['trials']} trials {s['outcomes']}; wrote {result.out}")
    return 0


def _names(text: str | None, flag: str) -> tuple[str, ...]:
    """A comma-separated list of names (None: none given); an empty name is a ConfigError."""
    if text is None:
        return ()
    names = tuple(n.strip() for n in text.split(","))
    if not all(names):
        raise ConfigError(f"{flag} takes comma-separated names, got {text!r}")
    return names


def _cmd_paper(args: argparse.Namespace) -> int:
    from pilot.eval.paper import PaperConfig, run
    from pilot.eval.paper_report import render

    only = _names(args.only, "--only")
    if args.source is not None:
        given = [flag for flag, value in (("--trials", args.trials), ("--quick", args.quick),
                                          ("--planners", args.planners),
                                          ("--resume", args.resume))
                 if value not in (None, False)]
        if given:
            raise ConfigError(f"pilot paper --from redraws a run without flying; it takes no "
                              f"{', '.join(given)}")
        out = args.out if args.out is not None else args.source
        written = render(args.source, only=only, out=out, overwrite=args.overwrite)
        print(f"redrew {len(written)} files from {args.source} into {out}")
        return 0
    if args.out is None:
        raise ConfigError("pilot paper: give --out DIR (or --from DIR to redraw a run)")
    if args.quick and args.trials is not None:
        raise ConfigError("pilot paper: --quick is 10 trials a cell; give it or --trials")
    config = PaperConfig(
        out=args.out, trials=10 if args.quick else 100 if args.trials is None else args.trials,
        seed=args.seed, only=only, planners=_names(args.planners, "--planners"),
        workers=args.workers, executor=args.executor, ray_address=args.ray_address,
        resume=args.resume, overwrite=args.overwrite, progress=not args.no_progress)
    try:
        out = run(config)
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        return _interrupted(err, f"finished cells and trials are kept in {args.out}; re-run "
                                 f"with --resume to complete them")
    render(out, only=only)
    print(f"wrote {out / 'report.md'}, {out / 'tables'} and {out / 'figures'}")
    return 0


def _cmd_robustness(args: argparse.Namespace) -> int:
    from pilot.eval.robustness import RobustnessConfig, run

    if args.quick and args.trials is not None:
        raise ConfigError("pilot robustness: --quick is 10 trials a cell; give it or --trials")
    config = RobustnessConfig(
        out=args.out, trials=10 if args.quick else 100 if args.trials is None else args.trials,
        seed=args.seed, workers=args.workers, resume=args.resume,
        progress=not args.no_progress)
    try:
        out = run(config)
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        return _interrupted(err, f"finished cells and trials are kept in {args.out}; re-run "
                                 f"with --resume to complete them")
    print(f"wrote {out / 'robustness.md'}, {out / 'robustness.json'} and "
          f"{out / 'robustness.png'}")
    return 0


def _cmd_ros2(args: argparse.Namespace) -> int:
    require_ros2("pilot ros2")
    from pilot.ros2.node import NodeConfig, PilotNode

    config = NodeConfig.load(args.config, model=args.model, planner=args.planner,
                             platform=args.platform, domain_id=args.domain_id)
    if args.replay is not None:
        from pilot.ros2.replay import replay

        r = replay(args.replay, config)
        print(f"replayed {r.frames} frames of {args.replay}: {r.plans} plans, holds "
              f"{r.holds or 'none'}; node latency median {r.latency_ms_median:.2f} ms")
        return 0
    node = PilotNode(config)
    node.attach()
    print(f"pilot ros2: {config.planner} on domain {config.domain_id}, listening on "
          f"{config.topics['depth']}, {config.topics['odometry']}, {config.topics['goal']} "
          f"(Ctrl-C stops)", flush=True)
    try:
        while True:
            node.spin_once(1.0)
            if node.summary is not None:  # every 100 frames answered
                print(node.summary, flush=True)
                node.summary = None
    except KeyboardInterrupt as err:
        return _interrupted(err, f"the node answered {len(node.latency_s)} frames")


def _cmd_collect(args: argparse.Namespace) -> int:
    from pilot.data.store import describe
    from pilot.rollout import CollectConfig, collect

    config = CollectConfig(
        platform=args.platform, arena=args.arena, episodes=args.episodes, seed=args.seed,
        workers=args.workers, out=args.out,
        planner_options=parse_options(args.planner_option, "--planner-option"),
        slots=args.slots, perturb_mps=args.perturb, executor=args.executor,
        ray_address=args.ray_address, progress=not args.no_progress,
        episode=EpisodeConfig(vehicle=parse_options(args.vehicle_option, "--vehicle-option")))
    try:
        result = collect(config)
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        return _interrupted(err, f"committed episodes are kept in {args.out}; re-run the "
                                 f"same command to resume")
    print(f"collected {result.collected} episodes ({result.steps} steps); "
          f"{describe(result.store.info())}")
    return 0


def _cmd_dataset(args: argparse.Namespace) -> int:
    from pilot.data.store import DatasetError, DemoStore, describe

    store = DemoStore(args.path)
    if args.action == "info":
        print(describe(store.info()))
        return 0
    problems = store.check()
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise DatasetError(f"{args.path}: check failed: {problems[0]}{more}")
    print(f"{args.path}: ok ({store.committed.episodes} episodes, {store.committed.steps} "
          f"steps, every chunk read)")
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    require_torch("pilot train")
    from pilot.policy.train import train
    from pilot.rollout.recipe import train_config

    config = train_config(args.config, sets=args.set, dataset=args.dataset, out=args.out,
                          epochs=args.epochs)
    try:
        result = train(config, resume=args.resume, progress=not args.no_progress)
    except KeyboardInterrupt as err:
        return _interrupted(err, f"finished epochs are kept in {config.out}; re-run with "
                                 f"--resume to continue")
    last = result.history[-1] if result.history else {}
    scores = ", ".join(f"{k} {v:.4f}" for k, v in last.items() if k.startswith("val_"))
    print(f"trained {result.epochs} epochs in {result.wall_s:.0f} s; {scores}; wrote "
          f"{result.checkpoint}")
    return 0


def _cmd_train_rl(args: argparse.Namespace) -> int:
    require_torch("pilot train-rl")
    from pilot.rollout.train_rl import train_rl

    config = RLConfig(out=args.out, total_steps=args.steps, seed=args.seed, envs=args.envs,
                      eval_every_steps=args.eval_every, eval_episodes=args.eval_episodes)
    try:
        record = train_rl(config, resume=args.resume, progress=not args.no_progress)
    except KeyboardInterrupt as err:
        return _interrupted(err, f"the last evaluation's state is kept in {config.out}; "
                                 f"re-run with --resume to continue")
    print(f"trained {record['steps']} steps in {record['wall_s']:.0f} s; held-out SR "
          f"{record['success_rate']:.2f}, return {record['return']:.1f}; wrote "
          f"{config.out}/best.safetensors")
    return 0


def _cmd_dagger(args: argparse.Namespace) -> int:
    require_torch("pilot dagger")
    from pilot.rollout.dagger import dagger
    from pilot.rollout.recipe import dagger_config

    config = dagger_config(args.config, sets=args.set, out=args.out, rounds=args.rounds,
                               workers=args.workers, executor=args.executor,
                               ray_address=args.ray_address,
                               progress=False if args.no_progress else None)
    try:
        result = dagger(config)
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        return _interrupted(err, f"finished rounds, committed episodes and finished epochs "
                                 f"are kept in {config.out}; re-run the same command to "
                                 f"resume")
    c = result.chosen
    print(f"{len(result.rounds)} rounds done; chosen ({c['select']}): round {c['round']}, "
          f"{c['checkpoint']}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from pilot.demo import run_demo

    try:
        summary = run_demo(args.out, trials=args.trials, seed=args.seed, arena=args.arena,
                           checkpoint=args.checkpoint, workers=args.workers,
                           progress=not args.no_progress, overwrite=args.overwrite)
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        return _interrupted(err, f"nothing is kept (pilot demo has no resume; running it "
                                 f"again replaces {args.out})")
    print(summary["table"], end="")
    print(f"wrote {Path(args.out) / 'demo.png'} and {Path(args.out) / 'summary.json'}")
    return 0


def _cmd_make(args: argparse.Namespace) -> int:
    from pilot.rollout.recipe import load_recipe, recipe_names

    if args.list:
        print("\n".join(recipe_names()))
        return 0
    if args.name is None:
        raise ConfigError("pilot make: give a recipe name or file (pilot make --list names "
                          "them)")
    recipe = load_recipe(args.name, sets=args.set)
    require_torch("pilot make")
    from pilot.rollout.make import make

    root = Path(args.out) if args.out is not None else Path("make") / recipe.name
    try:
        result = make(recipe, root, resume=args.resume, progress=not args.no_progress)
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        return _interrupted(err, f"finished stages and the interrupted stage's progress are "
                                 f"kept in {root}; re-run with --resume to continue")
    times = ", ".join(f"{name} {row['wall_s']:.0f} s" for name, row in result.stages.items())
    print(f"made {recipe.name} in {result.root}: {result.files['safetensors'].name}, "
          f"{result.files['onnx'].name}, {result.files['json'].name} ({times})")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    require_torch("pilot export")
    from pilot.deploy import Runtime
    from pilot.deploy.export import export_onnx

    path = export_onnx(args.checkpoint, args.out)
    runtime = Runtime(path)
    print(f"wrote {path} ({runtime.config['variant']}, depth {runtime.depth_shape}, weights "
          f"sha256 {runtime.weights_sha256[:12]}…)")
    return 0


#: the configs whose fields the numeric flags set (by name: those behind an extra are
#: imported only when a flag is parsed or its help shown; pilot.domain.Flag)
EVALUATE = "pilot.eval.montecarlo:EvaluateConfig"
PAPER = "pilot.eval.paper:PaperConfig"
ROBUSTNESS = "pilot.eval.robustness:RobustnessConfig"
COLLECT = "pilot.rollout.collect:CollectConfig"
TRAIN = "pilot.policy.config:TrainConfig"
DAGGER = "pilot.rollout.dagger:DaggerConfig"
NODE = "pilot.ros2.node:NodeConfig"
SEED = Domain(ge=0, le=MAX_SEED, kind="definition")


class HelpFormatter(argparse.HelpFormatter):
    """``--help`` names each numeric option's domain (:class:`pilot.domain.Flag`) and each
    option's default, except where there is none to name (an unset option, a flag that is
    off)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help
        domain = getattr(action.type, "domain", None)
        if domain is not None:
            text = f"{text} [{domain.text(action.metavar or action.dest.upper())}]"
        if action.default in (None, False, [], argparse.SUPPRESS) or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


class Subcommands(argparse._SubParsersAction):
    """Subcommands whose own ``--help`` opens with the line ``pilot --help`` lists them by."""

    def add_parser(self, name: str, **kwargs):
        if "help" in kwargs:
            kwargs.setdefault("description", kwargs["help"])
        return super().add_parser(name, **kwargs)


def _add_set(parser: argparse.ArgumentParser, example: str) -> None:
    """``--set NAME=VALUE`` (repeatable): any field of the command's config, dotted for a
    nested one, coerced by the field's type (:func:`pilot.validation.apply_sets`)."""
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help=f"set a config field (repeatable; dotted for a nested one), "
                        f"e.g. {example}")


class Parser(argparse.ArgumentParser):
    """argparse whose mistakes are a :class:`ConfigError` (one line, exit 2) instead of a
    usage block and exit 2 from inside ``parse_args``."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)
        self.register("action", "parsers", Subcommands)

    def error(self, message: str):
        command = self.prog.removeprefix("pilot").strip()
        where = f"{command}: " if command else ""
        raise ConfigError(f"{where}{message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="pilot", description="PILOT: learned, vision-based UAV motion "
                    "planning. Run 'pilot COMMAND --help' for a command's options.")
    parser.add_argument("--kernel-threads", type=Flag(threads.THREADS), help="numba threads "
                        "an in-process kernel may use (default $PILOT_KERNEL_THREADS, else 1: "
                        "beside other busy processes threads can stall; see pilot.threads)")
    sub = parser.add_subparsers(dest="command", required=True)
    arena = sub.add_parser("arena", help="generate an arena: JSON, top view and depth image")
    arena.add_argument("--platform", default="quadrotor", help=f"one of {', '.join(PLATFORMS)}")
    arena.add_argument("--name", default="dense", help="arena name (e.g. dense, narrow_gap)")
    arena.add_argument("--seed", type=Flag(SEED), default=0, help="the arena's seed")
    arena.add_argument("--out", default="out/arena", help="output directory")
    arena.add_argument("--no-noise", action="store_true", help="render the depth noise-free")
    arena.add_argument("--overwrite", action="store_true", help="replace another arena in OUT")
    arena.set_defaults(func=_cmd_arena)

    ev = sub.add_parser("evaluate", help="Monte Carlo evaluation of a planner")
    ev.add_argument("--planner", required=True, help="planner name (e.g. straight)")
    ev.add_argument("--platform", default="quadrotor", help=f"one of {', '.join(PLATFORMS)}")
    ev.add_argument("--arena", default="dense", help="arena name, or a saved arena FILE.json")
    ev.add_argument("--trials", type=Flag(EVALUATE, "trials"), default=100,
                    help="Monte Carlo trials")
    ev.add_argument("--seed", type=Flag(EVALUATE, "seed"), default=1000,
                    help="trial i uses seed SEED + i")
    ev.add_argument("--workers", type=Flag(EVALUATE, "workers"), default=1,
                    help="processes (results do not change)")
    ev.add_argument("--out", default="out/evaluate", help="output directory")
    ev.add_argument("--checkpoint", help="student planners: an .onnx export or a .safetensors "
                    "checkpoint (default for pilot: the shipped model)")
    ev.add_argument("--backend", choices=["onnx", "torch"],
                    help="student planners: onnxruntime (the default) or eager torch (needs "
                    "pilot-uav[train])")
    ev.add_argument("--planner-option", action="append", default=[], metavar="KEY=VALUE",
                    help="planner option (repeatable), e.g. speed_fraction=0.5; coerced to "
                    "the option's type")
    ev.add_argument("--vehicle-option", action="append", default=[], metavar="KEY=VALUE",
                    help="vehicle config field (repeatable), e.g. mode=point_mass")
    ev.add_argument("--world-option", action="append", default=[], metavar="KEY=VALUE",
                    help="flight condition (repeatable), e.g. wind_mps=4 turbulence=true "
                    "drift_pct=1 latency_factor=3 frame_drop=0.1 (docs/simulation.md)")
    ev.add_argument("--executor", default="process", choices=["process", "ray"],
                    help="where the trials run")
    ev.add_argument("--ray-address", help="Ray cluster address (default: a local instance)")
    ev.add_argument("--overwrite", action="store_true", help="replace existing results")
    ev.add_argument("--resume", action="store_true", help="complete an interrupted run")
    ev.add_argument("--record", action="store_true", help="also write each trial as a ROS 2 "
                    "bag, OUT/bags/<seed>.mcap (needs pilot-uav[ros2])")
    ev.add_argument("--no-progress", action="store_true", help="no progress bar")
    ev.set_defaults(func=_cmd_evaluate)

    pa = sub.add_parser("paper", help="the paper's tables and figures: fly the grid of its "
                        "evaluation (or redraw a run with --from)")
    pa.add_argument("--out", help="output directory (with --from: where to redraw; default "
                    "the run itself)")
    pa.add_argument("--from", dest="source", metavar="DIR", help="redraw the tables, figures "
                    "and report of a run from its kept files, without flying")
    pa.add_argument("--trials", type=Flag(PAPER, "trials"), help="trials a cell (default "
                    "100, the paper's)")
    pa.add_argument("--quick", action="store_true", help="10 trials a cell")
    pa.add_argument("--seed", type=Flag(PAPER, "seed"), default=1000,
                    help="trial i uses seed SEED + i")
    pa.add_argument("--only", help="comma-separated parts: table1..table6, mc_trajectory, "
                    "traj_vel_acc_quad, traj_vel_acc_fix, statistical_data, traj_vx_vy")
    pa.add_argument("--planners", help="comma-separated planner names added as rows of "
                    "Table III")
    pa.add_argument("--workers", type=Flag(PAPER, "workers"), default=2,
                    help="processes per cell (results do not change)")
    pa.add_argument("--executor", default="process", choices=["process", "ray"],
                    help="where the trials run")
    pa.add_argument("--ray-address", help="Ray cluster address (default: a local instance)")
    pa.add_argument("--resume", action="store_true", help="complete an interrupted run")
    pa.add_argument("--overwrite", action="store_true", help="replace an existing run")
    pa.add_argument("--no-progress", action="store_true", help="no progress bars")
    pa.set_defaults(func=_cmd_paper)

    rb = sub.add_parser("robustness", help="SR of the expert, the student and the baselines "
                        "in Dense against wind, odometry drift and onboard compute")
    rb.add_argument("--out", required=True, help="output directory")
    rb.add_argument("--trials", type=Flag(ROBUSTNESS, "trials"), help="trials a cell "
                    "(default 100)")
    rb.add_argument("--quick", action="store_true", help="10 trials a cell")
    rb.add_argument("--seed", type=Flag(ROBUSTNESS, "seed"), default=1000,
                    help="trial i uses seed SEED + i")
    rb.add_argument("--workers", type=Flag(ROBUSTNESS, "workers"), default=2,
                    help="processes (results do not change)")
    rb.add_argument("--resume", action="store_true", help="complete an interrupted run")
    rb.add_argument("--no-progress", action="store_true", help="no progress bar")
    rb.set_defaults(func=_cmd_robustness)

    ro = sub.add_parser("ros2", help="the student as a ROS 2 node over Cyclone DDS (no ROS "
                        "install), or --replay a recorded flight through it")
    ro.add_argument("--config", help="node config (YAML), e.g. configs/ros2.yaml")
    ro.add_argument("--model", help="an ONNX student (default: the shipped one)")
    ro.add_argument("--planner", help="the student's name (default pilot)")
    ro.add_argument("--platform", help=f"one of {', '.join(PLATFORMS)}")
    ro.add_argument("--domain-id", type=Flag(NODE, "domain_id"),
                    help="DDS domain (ROS_DOMAIN_ID)")
    ro.add_argument("--replay", metavar="FILE.mcap", help="feed a bag's goal, odometry and "
                    "depth (pilot evaluate --record) to the node over DDS")
    ro.set_defaults(func=_cmd_ros2)

    co = sub.add_parser("collect", help="record expert demonstrations into a zarr dataset")
    co.add_argument("--platform", default="quadrotor", help=f"one of {', '.join(PLATFORMS)}")
    co.add_argument("--arena", default="train", help="arena name (default: train)")
    co.add_argument("--episodes", type=Flag(COLLECT, "episodes"), default=400,
                    help="episodes the store should hold")
    co.add_argument("--seed", type=Flag(COLLECT, "seed"), default=0,
                    help="episode i uses seed SEED + i")
    co.add_argument("--workers", type=Flag(COLLECT, "workers"), default=1,
                    help="processes (the store does not change)")
    co.add_argument("--out", default="data/quadrotor.zarr", help="the store (a directory)")
    co.add_argument("--planner-option", action="append", default=[], metavar="KEY=VALUE",
                    help="expert option (repeatable), e.g. obstacle_points=all")
    co.add_argument("--vehicle-option", action="append", default=[], metavar="KEY=VALUE",
                    help="vehicle config field (repeatable)")
    co.add_argument("--slots", type=Flag(COLLECT, "slots"), default=10,
                    help="obstacle half-spaces kept per sample time")
    co.add_argument("--perturb", type=Flag(COLLECT, "perturb_mps", float), default=0.0,
                    metavar="MPS",
                    help="DART drift noise on the flown plan, m/s per horizontal axis "
                    "(the expert's own plan is recorded)")
    co.add_argument("--executor", default="process", choices=["process", "ray"],
                    help="where the trials run")
    co.add_argument("--ray-address", help="Ray cluster address (default: a local instance)")
    co.add_argument("--no-progress", action="store_true", help="no progress bar")
    co.set_defaults(func=_cmd_collect)

    ds = sub.add_parser("dataset", help="inspect a demonstration dataset")
    ds.add_argument("action", choices=["info", "check"],
                    help="info: a summary; check: verify lengths and read every chunk")
    ds.add_argument("path", help="the store (a .zarr directory)")
    ds.set_defaults(func=_cmd_dataset)

    tr = sub.add_parser("train", help="train the student on a demonstration dataset")
    tr.add_argument("--config", required=True, help="training config (YAML; its paths "
                    "relative to the working directory), or a shipped model's recipe name "
                    "(its train stage), e.g. pilot-s")
    tr.add_argument("--dataset", help="override the config's dataset")
    tr.add_argument("--out", help="override the config's run directory")
    tr.add_argument("--epochs", type=Flag(TRAIN, "epochs"), help="override the config's "
                    "epochs")
    _add_set(tr, "policy.encoder_width=32")
    tr.add_argument("--resume", action="store_true", help="continue an interrupted run")
    tr.add_argument("--no-progress", action="store_true", help="no progress bar")
    tr.set_defaults(func=_cmd_train)

    rl = sub.add_parser("train-rl", help="train the NavRL-style policy by PPO in the varied "
                        "training scenes")
    rl.add_argument("--out", required=True, help="run directory")
    rl.add_argument("--steps", type=Flag(RLConfig, "total_steps"), default=RLConfig.total_steps,
                    help="env steps in all")
    rl.add_argument("--seed", type=Flag(RLConfig, "seed"), default=RLConfig.seed,
                    help="the run's root seed")
    rl.add_argument("--envs", type=Flag(RLConfig, "envs"), default=RLConfig.envs,
                    help="scenes stepped together (one process)")
    rl.add_argument("--eval-every", type=Flag(RLConfig, "eval_every_steps"),
                    default=RLConfig.eval_every_steps,
                    help="env steps between held-out evaluations")
    rl.add_argument("--eval-episodes", type=Flag(RLConfig, "eval_episodes"),
                    default=RLConfig.eval_episodes,
                    help="held-out episodes of each evaluation")
    rl.add_argument("--resume", action="store_true", help="continue an interrupted run")
    rl.add_argument("--no-progress", action="store_true", help="no progress bar")
    rl.set_defaults(func=_cmd_train_rl)

    da = sub.add_parser("dagger", help="DAgger: fly the student in training scenes, label "
                        "every state with the expert, retrain on the aggregate")
    da.add_argument("--config", required=True, help="DAgger config (YAML), or a shipped "
                    "model's recipe name (its dagger stage), e.g. pilot")
    da.add_argument("--out", help="override the config's run directory")
    da.add_argument("--rounds", type=Flag(DAGGER, "rounds"), help="override the config's "
                    "rounds (more extends a finished run)")
    da.add_argument("--workers", type=Flag(DAGGER, "workers"),
                    help="processes (the store does not change)")
    da.add_argument("--executor", choices=["process", "ray"], help="where the episodes run "
                    "(default: the config's)")
    da.add_argument("--ray-address", help="Ray cluster address (default: a local instance)")
    da.add_argument("--no-progress", action="store_true", help="no progress bars")
    _add_set(da, "beta=0.25")
    da.set_defaults(func=_cmd_dagger)

    de = sub.add_parser("demo", help="the shipped student beside the expert, with a figure")
    de.add_argument("--out", default="pilot-demo", help="output directory")
    de.add_argument("--trials", type=Flag(EVALUATE, "trials"), default=5,
                    help="trials of each planner")
    de.add_argument("--seed", type=Flag(EVALUATE, "seed"), default=1000,
                    help="trial i uses seed SEED + i")
    de.add_argument("--arena", default="dense", help="quadrotor arena name")
    de.add_argument("--checkpoint", help="a student: .onnx, or .safetensors with "
                    "pilot-uav[train] (default: the shipped model)")
    de.add_argument("--workers", type=Flag(EVALUATE, "workers"), default=1,
                    help="processes (results do not change)")
    de.add_argument("--overwrite", action="store_true", help="replace a demo of other "
                    "settings in OUT (the same demo is replaced without it)")
    de.add_argument("--no-progress", action="store_true", help="no progress bar")
    de.set_defaults(func=_cmd_demo)

    mk = sub.add_parser("make", help="make a shipped model from nothing by its recipe: "
                        "collect, train, DAgger, export and share, provenance")
    mk.add_argument("name", nargs="?", help="a recipe name (pilot make --list) or a recipe "
                    "file (YAML)")
    mk.add_argument("--out", help="the make's root, where every stage writes (default: "
                    "make/NAME)")
    mk.add_argument("--resume", action="store_true", help="continue an interrupted make")
    mk.add_argument("--list", action="store_true", help="name the shipped models' recipes")
    mk.add_argument("--no-progress", action="store_true", help="no progress bars")
    _add_set(mk, "train.epochs=1 or collect.0.episodes=2")
    mk.set_defaults(func=_cmd_make)

    ex = sub.add_parser("export", help="export a student to ONNX (one streaming step)")
    ex.add_argument("--checkpoint", help="a .safetensors checkpoint (default: the shipped "
                    "model)")
    ex.add_argument("--out", default="model.onnx", help="the ONNX file to write")
    ex.set_defaults(func=_cmd_export)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; bad input is one line on stderr and exit status 2, an interrupt
    one line and exit status 130."""
    command = "the command"
    with stop_signals():
        try:
            args = build_parser().parse_args(argv)
            command = f"pilot {args.command}"
            if args.kernel_threads is not None:
                threads.set_kernel_threads(args.kernel_threads)
            return args.func(args)
        except (PilotError, OSError) as err:
            message = " ".join(str(err).split())  # one line, whatever the message held
            print(f"pilot: error: {message}", file=sys.stderr)
            return 2
        except (KeyboardInterrupt, BrokenProcessPool) as err:  # outside a command's own
            return _interrupted(err, f"{command} did not finish; run it again")


if __name__ == "__main__":
    sys.exit(main())
