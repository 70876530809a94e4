"""Every generated table of the docs and the lab, declared as data, and the check that the
markdown agrees with its files (a development tool of the source checkout, not in the wheel).

A generated table sits in ``README.md``, ``results/README.md``, ``docs/*.md`` or
``lab/**/README.md`` between two markers::

    <!-- table: expert -->

    | … |

    <!-- /table -->

:data:`TABLES` declares each table by what it shows, not by code: a list of evaluation runs
(a run folder — ``results/<planner>`` or a lab experiment's ``lab/<name>/results/<run>`` —
a label and the columns to show, in one of a few layouts: :class:`Full`,
:class:`BesidePaper`, :class:`Grid`, :class:`ByArena`, :class:`ByRun`), a JSON file and its
fields (:class:`Json`: the benchmarks' ``benchmarks/results/*.json``, a model's provenance
JSON), the DAgger logs of runs (:class:`DaggerRounds`), or, for the few tables that are the
code's own constants (the arenas, the store schema, the ROS 2 topics) or the ``pilot paper``
run's, a function (:class:`Computed`). The product's docs render from ``results/``,
``benchmarks/results/`` and the package; the lab's READMEs from their own folders too.

``python tools/tables.py`` rewrites every block in place; ``python tools/tables.py
--check`` writes nothing and exits 1 naming each block that differs from its files (or
that names no known table, which a rewrite leaves as it is and also exits 1 for).
``tests/test_docs_tables.py`` runs the check and fails on any markdown table outside a block.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pilot.eval.metrics import wilson
from pilot.eval.paper_numbers import PAPER
from pilot.eval.report import arena_label, table_markdown

#: the repository root (this file is tools/tables.py)
ROOT = Path(__file__).resolve().parents[1]
QUADROTOR_ARENAS = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap")
FIXEDWING_ARENAS = ("sparse", "moderate", "dense")
#: the fixed-wing arenas before the calibration, kept as ``*-hard`` (docs/arenas.md)
FIXEDWING_HARD = ("sparse-hard", "moderate-hard", "dense-hard")
SEVERAL = ("sparse", "moderate", "dense")  # Tables IV and V

#: the in-process paths of benchmarks/bench_load.py, by their JSON keys
LOAD_PATHS = {"render_64x112_ms": "depth render, 64×112 (ms)",
              "expert_step_ms": "expert planning step (ms)",
              "student_step_ms": "student planning step (ms)", "demo_s": "`pilot demo` (s)"}
LOAD_SETTINGS = {"serial": "serial (default)", "threads": "parallel, all cores (before)"}

BLOCK = re.compile(r"(<!-- table: ([\w-]+) -->\n)(.*?)(<!-- /table -->)", re.S)


# -- reading the files ------------------------------------------------------------------------

def load_summary(folder: str, platform: str, arena: str, root: Path = ROOT) -> dict[str, Any]:
    """``<folder>/<platform>_<arena>/summary.json`` (``folder`` relative to the root)."""
    return json.loads((Path(root) / folder / f"{platform}_{arena}" / "summary.json").read_text())


def load_json(path: str, root: Path = ROOT) -> Any:
    return json.loads((Path(root) / path).read_text())


def load_benchmark(name: str, root: Path = ROOT) -> dict[str, Any]:
    return load_json(f"benchmarks/results/{name}.json", root)


def committed_runs(root: Path = ROOT) -> list[Path]:
    """Every committed evaluation run made by ``tools/refresh.py`` (a ``summary.json`` in
    ``results/<label>/<platform>_<arena>/`` or ``lab/<experiment>/results/<label>/…``),
    sorted."""
    root = Path(root)
    found = [*root.glob("results/*/*/summary.json"), *root.glob("lab/*/results/*/*/summary.json")]
    return sorted(p.parent for p in found)


def validation_runs(root: Path = ROOT) -> list[Path]:
    """The runs at the validation seeds (``lab/validation-seeds/validation-<seed>/<run>/…``)."""
    return sorted(p.parent for p in Path(root).glob("lab/validation-seeds/*/*/*/summary.json"))


def machine_file(run: Path) -> Path:
    """The ``machine.json`` that records a committed run: the one of its results folder."""
    return run.parent.parent / "machine.json"


# -- formatting -------------------------------------------------------------------------------

def sig(x: float | None, digits: int = 3) -> str:
    """``x`` to ``digits`` significant figures, trailing zeros kept (2.70), no exponent."""
    if x is None:
        return "-"
    if abs(x) >= 10 ** (digits - 1):
        return f"{x:.0f}"
    return f"{x:#.{digits}g}".rstrip(".")


def f3(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def pct(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def markdown(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def sr_interval(summary: dict[str, Any]) -> str:
    """``SR [lo, hi]``: the success rate with its 95 % Wilson interval (%)."""
    lo, hi = wilson(summary["outcomes"]["success"], summary["trials"])
    return f"{summary['sr']:.0f} [{lo:.0f}, {hi:.0f}]"


def _outcomes(s: dict[str, Any]) -> str:
    o = s["outcomes"]
    return f"{o['collision']} / {o['timeout']} / {o['out_of_bounds']}"


def _per_trial(keys: Sequence[str], digits: int, planner: str | None = None):
    def cells(s: dict[str, Any]) -> list[str]:
        if "events" not in s or (planner is not None and s.get("planner") != planner):
            return ["-"] * len(keys)
        return [f"{s['events'].get(k, 0) / s['trials']:.{digits}f}" for k in keys]
    return cells


#: the columns a run can show: name → (heads, cells of a summary); a paper row (the paper's
#: SR, D2NO, TL, CT) fills what it has and "-" elsewhere
COLUMNS: dict[str, tuple[tuple[str, ...], Callable[[dict[str, Any]], list[str]]]] = {
    "sr": (("SR (%)",), lambda s: [f"{s['sr']:.0f}"]),
    "sr_ci": (("SR (%) [95 % CI]",), lambda s: [sr_interval(s)]),
    "d2no": (("D2NO (m)",), lambda s: [f3(s["d2no"])]),
    "tl": (("TL (m)",), lambda s: [f3(s["tl"])]),
    "ct": (("CT (ms)",), lambda s: [f3(s["ct_ms"])]),
    "outcomes": (("collided / timed out / left",), lambda s: [_outcomes(s)]),
    "ego_events": (("emergency stops / trial", "failed replans / trial",
                    "A* failures / trial"),
                   _per_trial(("emergency_stop", "replan_failed", "astar_failed"), 2,
                              planner="ego")),
    "navrl_events": (("gated-off steps / trial", "shield solves / trial",
                      "shield failures / trial"),
                     _per_trial(("direct", "shield", "shield_failed"), 1, planner="navrl")),
    "smoothness": (("THS μ", "THS σ²", "TCS μ", "TCS σ²"),
                   lambda s: [sig(s["ths_mean"]), sig(s["ths_var"]), sig(s["tcs_mean"]),
                              sig(s["tcs_var"])]),
    "stall": (("flown < 8 m/s (%)", "planned < 8 m/s (%)"),
              lambda s: [pct(s.get("under_speed_pct")), pct(s.get("under_speed_cmd_pct"))]),
    "over_speed": (("time over 3 m/s (%)",), lambda s: [pct(s.get("over_speed_pct"))]),
    "over_accel": (("time over 4 m/s² (%)",), lambda s: [pct(s.get("over_accel_pct"))]),
    **{f"{event}s": ((f"{event.removeprefix('guard_')}s / trial",), _per_trial((event,), 1))
       for event in ("guard_repair", "guard_brake")},
}
PAPER_FIELDS = {"sr": 0, "sr_ci": 0, "d2no": 1, "tl": 2, "ct": 3}


def _paper_cells(column: str, numbers: Sequence[float]) -> list[str]:
    if column in PAPER_FIELDS:
        x = numbers[PAPER_FIELDS[column]]
        return [f"{x:.0f}" if column.startswith("sr") else f3(x)]
    return ["-"] * len(COLUMNS[column][0])


# -- the layouts ------------------------------------------------------------------------------

Run = tuple[str, str]  # (run folder relative to the root, label)


@dataclass(frozen=True)
class Full:
    """Every metric (``pilot evaluate``'s own table): one row per (run folder, platform,
    arena, label or None for the planner's name)."""

    runs: tuple[tuple[str, str, str, str | None], ...]

    def folders(self) -> set[str]:
        return {r[0] for r in self.runs}

    def render(self, root: Path) -> str:
        rows = []
        for folder, platform, arena, label in self.runs:
            s = load_summary(folder, platform, arena, root)
            s = dict(s, arena=arena_label(platform, arena))
            rows.append(s if label is None else dict(s, planner=label))
        return table_markdown(rows)


@dataclass(frozen=True)
class BesidePaper:
    """The paper's layout: per arena, our runs then the paper's algorithms, one row each."""

    platform: str
    arenas: tuple[str, ...]
    runs: tuple[Run, ...]
    paper: tuple[str, ...]
    columns: tuple[str, ...] = ("sr_ci", "d2no", "tl", "ct")
    #: run folder → the arenas it was flown in (the others: all of ``arenas``)
    only: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def folders(self) -> set[str]:
        return {f for f, _ in self.runs}

    def render(self, root: Path) -> str:
        head = ("Evaluation arenas", "Algorithms", *(h for c in self.columns
                                                     for h in COLUMNS[c][0]))
        rows = []
        for a in self.arenas:
            group = [[label, *(x for c in self.columns
                               for x in COLUMNS[c][1](load_summary(f, self.platform, a, root)))]
                     for f, label in self.runs if a in self.only.get(f, (a,))]
            group += [[f"paper {algorithm}",
                       *(x for c in self.columns
                         for x in _paper_cells(c, PAPER[self.platform][a][algorithm]))]
                      for algorithm in self.paper]
            rows += [[arena_label(self.platform, a) if i == 0 else "", *row]
                     for i, row in enumerate(group)]
        return markdown(head, rows)


@dataclass(frozen=True)
class Grid:
    """One row per run, one column per arena, one cell (``sr`` or ``sr_ci``) each; a last
    row of the paper's PILOT when ``paper_row``."""

    platform: str
    arenas: tuple[str, ...]
    runs: tuple[Run, ...]
    corner: str
    cell: str = "sr"
    paper_row: bool = False

    def folders(self) -> set[str]:
        return {f for f, _ in self.runs}

    def render(self, root: Path) -> str:
        rows = [[label, *(COLUMNS[self.cell][1](load_summary(f, self.platform, a, root))[0]
                          for a in self.arenas)] for f, label in self.runs]
        if self.paper_row:
            rows.append(["paper PILOT", *(f"{PAPER[self.platform][a]['PILOT'][0]:.0f}"
                                          for a in self.arenas)])
        return markdown((self.corner, *(arena_label(self.platform, a) for a in self.arenas)),
                        rows)


@dataclass(frozen=True)
class ByArena:
    """One row per arena; each column one (run folder, column name, head), or the paper's
    SR of an algorithm (``("paper", algorithm, head)``)."""

    platform: str
    arenas: tuple[str, ...]
    columns: tuple[tuple[str, str, str], ...]

    def folders(self) -> set[str]:
        return {f for f, _, _ in self.columns if f != "paper"}

    def render(self, root: Path) -> str:
        def cell(folder: str, column: str, a: str) -> str:
            if folder == "paper":
                return f"{PAPER[self.platform][a][column][0]:.0f}"
            return COLUMNS[column][1](load_summary(folder, self.platform, a, root))[0]

        rows = [[arena_label(self.platform, a), *(cell(f, c, a) for f, c, _ in self.columns)]
                for a in self.arenas]
        return markdown(("Evaluation arenas", *(h for _, _, h in self.columns)), rows)


@dataclass(frozen=True)
class ByRun:
    """One arena: one row per run, one column per column name."""

    platform: str
    arena: str
    runs: tuple[Run, ...]
    columns: tuple[str, ...]
    corner: str

    def folders(self) -> set[str]:
        return {f for f, _ in self.runs}

    def render(self, root: Path) -> str:
        head = (self.corner, *(h for c in self.columns for h in COLUMNS[c][0]))
        rows = [[label, *(x for c in self.columns
                          for x in COLUMNS[c][1](load_summary(f, self.platform, self.arena,
                                                              root)))]
                for f, label in self.runs]
        return markdown(head, rows)


Cell = str | Callable[[dict[str, Any], Any], str]


@dataclass(frozen=True)
class Json:
    """A JSON file (relative to the root) and its fields: ``rows`` picks the row dicts out
    of the file's data; each column is a head and either a ``str.format`` template over the
    row's fields or a function of (row, the whole file's data)."""

    path: str
    rows: Callable[[Any], Sequence[dict[str, Any]]]
    columns: tuple[tuple[str, Cell], ...]
    head: Callable[[Any], Sequence[str]] | None = None  # heads that need the data

    def folders(self) -> set[str]:
        return {str(Path(self.path).parent)}

    def render(self, root: Path) -> str:
        data = load_json(self.path, root)

        def cell(c: Cell, row: dict[str, Any]) -> str:
            return c.format_map(row) if isinstance(c, str) else c(row, data)

        head = self.head(data) if self.head else [h for h, _ in self.columns]
        return markdown(head, [[cell(c, row) for _, c in self.columns]
                               for row in self.rows(data)])


def bench(name: str) -> str:
    return f"benchmarks/results/{name}.json"


@dataclass(frozen=True)
class DaggerRounds:
    """Each round of DAgger runs: ``(label, rounds.jsonl copy)`` per run."""

    runs: tuple[tuple[str, str], ...]

    def folders(self) -> set[str]:
        return {str(Path(p).parent) for _, p in self.runs}

    def render(self, root: Path) -> str:
        rows = []
        for label, path in self.runs:
            for line in (Path(root) / path).read_text().splitlines():
                r = json.loads(line)
                held = "-" if r["sr_held_out"] is None else f"{r['sr_held_out']:.0f}"
                rows.append([label, str(r["round"]), f"{r['beta']:.3g}", str(r["episodes"]),
                             f"{r['sr_flown']:.0f}", held, str(r["steps_total"]),
                             f"{r['fly_s']:.0f}", f"{r['train_s']:.0f}",
                             sig(r["val_imitation"])])
        return markdown(("run", "round", "β", "episodes", "SR flown (%)", "SR held out (%)",
                         "DAgger steps", "fly (s)", "train (s)", "val imitation"), rows)


@dataclass(frozen=True)
class Computed:
    """A table that is the code's own constants, or needs more than fields: a function of the
    root, and the folders it reads."""

    function: Callable[[Path], str]
    reads: tuple[str, ...] = ()

    def folders(self) -> set[str]:
        return set(self.reads)

    def render(self, root: Path) -> str:
        return self.function(root)


Table = Full | BesidePaper | Grid | ByArena | ByRun | Json | DaggerRounds | Computed


# -- the computed tables ----------------------------------------------------------------------

def _arenas(root: Path) -> str:
    """The named arenas of both platforms, from :mod:`pilot.world.arenas`."""
    from pilot.world import arenas as A

    def one(d: float) -> str:
        return f"1/{round(1 / d)}" if d > 0 else "0"

    def density(lo: float, hi: float) -> str:
        return one(lo) if lo == hi else f"U[{one(lo)}, {one(hi)}]"

    def what(spec, lay) -> str:
        r0, r1 = spec.radius or lay.radius
        walls = [n for n, p in enumerate(spec.walls_p or A.VARIED["walls_p"]) if p > 0]
        return {
            A.vertical_cylinder: f"vertical cylinders, r ~ U[{r0:g}, {r1:g}] m, "
                                 f"{lay.obstacle_top:g} m tall",
            A.tilted_cylinder: f"cylinders, r ~ U[{r0:g}, {r1:g}] m, each axis tilted "
                               f"U[0°, {math.degrees(A.MAX_TILT_RAD):.0f}°] toward a random "
                               "azimuth",
            A.cube: f"cubes, side U[{A.CUBE_SIDE_M[0]:g}, {A.CUBE_SIDE_M[1]:g}] m, random yaw, "
                    "centres over the flight band",
            "walls": f"2–3 walls across the whole flight region, each with one "
                     f"{A.GAP_SIDE_M:g} m square opening",
            "varied": "every seed its own mix: vertical and tilted cylinders and cubes "
                      f"(each in the mix with p = 0.6), {walls[0]}–{walls[-1]} walls with 1–2 "
                      "openings of "
                      f"U[{A.OPENING_SIDE_M[0]:g}, {A.OPENING_SIDE_M[1]:g}] m × "
                      f"U[{A.OPENING_SIDE_M[0]:g}, {A.OPENING_SIDE_M[1]:g}] m; start and "
                      "goal varied in y and z, a start heading and speed (below)",
        }[spec.draw] + ("" if spec.endpoint_z is None else
                        f"; start and goal z fixed at {spec.endpoint_z[0]:g} m (the varied "
                        "stream otherwise)")

    rows = []
    for platform, specs in A.ARENAS.items():
        lay = A.LAYOUTS[platform]
        for name, spec in specs.items():
            drawn = isinstance(spec.draw, str)
            if spec.scene is not None:  # a scene family: its function says what it draws
                rows.append([platform, f"`{name}`", " ".join(spec.scene.__doc__.split()),
                             "-", "-"])
                continue
            if spec.draw == "varied":
                lo, hi = A.VARIED["density"]
                rows.append([platform, f"`{name}`", what(spec, lay), density(lo, hi) +
                             " (½ with walls)", "-"])
                continue
            lo, hi = (round(d * lay.region_area) for d in spec.density)
            count = "-" if drawn else (str(lo) if lo == hi else f"{lo}–{hi}")
            rows.append([platform, f"`{name}`", what(spec, lay),
                         "-" if drawn else density(*spec.density), count])
    return markdown(("platform", "name", "obstacles", "density (per m²)", "count"), rows)


def _grammar(root: Path) -> str:
    """The training grammar's one table of probabilities and ranges."""
    from pilot.world.grammar import GRAMMAR

    def shown(value: Any) -> str:
        if isinstance(value, dict):
            return ", ".join(f"{k} {v:g}" for k, v in value.items())
        if isinstance(value, tuple) and all(isinstance(v, str) for v in value):
            return ", ".join(value)
        if isinstance(value, tuple):
            return " / ".join(f"{v:.4g}" for v in value)
        return f"{value:.4g}"

    return markdown(("key", "value"), [[f"`{k}`", shown(v)] for k, v in GRAMMAR.items()])


#: the scene families no model trains on or is chosen by (pilot.world.heldout), and the
#: training grammar beside them
HELDOUT = ("grammar", "colonnade", "stairwell", "room", "undergrowth")


def _grammar_student(root: Path) -> str:
    """Successes at ``--seed 5000`` of the shipped student and the grammar candidates
    (``lab/grammar-student/decision.json``)."""
    d = load_json("lab/grammar-student/decision.json", root)
    rounds = d["candidates"]
    rows = [[f"`{cell}`", str(shipped), *(str(rounds[r]["success"][cell]) for r in rounds)]
            for cell, shipped in d["shipped_success"].items()]
    rows.append(["total", str(d["shipped_total"]), *(str(rounds[r]["total"]) for r in rounds)])
    return markdown(("cell", "shipped pilot", *(r.replace("-", " ") for r in rounds)), rows)


def _robustness(name: str) -> Callable[[Path], str]:
    """One table of the committed ``pilot robustness`` run, as the command renders it
    (``results/robustness/robustness.json``)."""
    def render(root: Path) -> str:
        from pilot.eval.robustness import table

        return table(load_json(f"{R}/robustness/robustness.json", root), name)
    return render


def _heldout(root: Path) -> str:
    """SR [95 % CI] and failures of the expert and the shipped student in each family, and
    the student's SR over the trials the expert solves (``results/heldout_paired.json``)."""
    paired = json.loads((root / R / "heldout_paired.json").read_text())["families"]
    rows = []
    for arena in HELDOUT:
        row = [f"`{arena}`"]
        for planner in ("expert", "pilot"):
            s = load_summary(f"{R}/{planner}", "quadrotor", arena, root)
            row += [sr_interval(s), _outcomes(s)]
        pair = paired[arena]
        lo, hi = wilson(pair["pilot_solved_of_those"], pair["expert_solved"])
        share = 100 * pair["pilot_solved_of_those"] / pair["expert_solved"]
        rows.append([*row, f"{share:.0f} [{lo:.0f}, {hi:.0f}] of {pair['expert_solved']}"])
    return markdown(("family", "expert SR (%)", "expert collision / timeout / out",
                     "pilot SR (%)", "pilot collision / timeout / out",
                     "pilot SR where the expert succeeds (%)"), rows)


def _zarr_arrays(root: Path) -> str:
    """The per-step arrays of a demonstration store, from :mod:`pilot.data.schema`."""
    from pilot.data.schema import STEP_ARRAYS

    return markdown(("`data/<name>`", "dtype", "shape and meaning"),
                    [[f"`{k}`", dtype, text.replace("|", "\\|")]
                     for k, (dtype, text) in STEP_ARRAYS.items()])


def _ros2_topics(root: Path) -> str:
    """The node's topics (:data:`pilot.ros2.node.TOPIC_SPECS`, the defaults of ``TOPICS``)."""
    from pilot.ros2.node import TOPIC_SPECS, TOPICS

    rows = [[("in: " if role in ("depth", "odometry", "goal") else "out: ") +
             role.replace("_", " "), f"`{TOPICS[role]}`", *TOPIC_SPECS[role]]
            for role in TOPICS]
    return markdown(("role", "topic (default)", "type", "QoS", "frame"), rows)


#: the packages whose declared domains each page of docs/domains*.md lists
DOMAIN_PAGES = {
    "domains_flight": ("pilot.vehicles", "pilot.sim", "pilot.sensors", "pilot.geometry",
                       "pilot.planners"),
    "domains_planners": ("pilot.expert", "pilot.baselines", "pilot.mapping"),
    "domains_runs": ("pilot.policy", "pilot.rollout", "pilot.eval", "pilot.ros2"),
}


def _domains(packages: tuple[str, ...]) -> Callable[[Path], str]:
    """Every declared domain (:mod:`pilot.domain`) of the configs in ``packages``."""
    def table(root: Path) -> str:
        from pilot.domain import declared_classes, domains

        rows = [[f"`{cls.__name__}.{name}`", d.text(),
                 f"{d.kind}: {d.note}" if d.note else d.kind]
                for cls in declared_classes() if cls.__module__.startswith(packages)
                for name, d in domains(cls).items()]
        return markdown(("field", "domain", "bound"), rows)
    return table


def _flag_domains(root: Path) -> str:
    """Every numeric flag of the CLI with the domain of the config field it sets."""
    from pilot.cli import build_parser
    from pilot.domain import Flag

    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    rows = []
    for command, sub in commands.items():
        for action in sub._actions:
            if isinstance(action.type, Flag):
                sets = (f"`{action.type.config.rsplit(':', 1)[-1]}.{action.type.name}`"
                        if isinstance(action.type.config, str) else
                        f"`{action.type.config.__name__}.{action.type.name}`"
                        if isinstance(action.type.config, type) else "-")
                domain = action.type.domain
                rows.append([f"`pilot {command}`", f"`{action.option_strings[-1]}`",
                             domain.text(action.metavar or action.dest.upper()), sets])
    return markdown(("command", "flag", "domain", "sets"), rows)


def _paper_part(name: str, claims: bool = False) -> Callable[[Path], str]:
    """One table of the committed ``pilot paper`` run (``results/paper``), rendered by the
    package's own :mod:`pilot.eval.paper_report`, and with ``claims`` the paper's claims
    checked under it."""
    def table(root: Path) -> str:
        from pilot.eval.paper_report import claims_markdown, load_run, tables

        run = load_run(Path(root) / "results" / "paper")
        text = tables(run, [name])[name][0]
        found = claims_markdown(run, name) if claims else ""
        return text + (f"\nThe paper's claims, arena by arena:\n\n{found}" if found else "")
    return table


def _bench_latency(root: Path) -> str:
    d = load_benchmark("bench_latency", root)
    e, cpu, paper = d["expert"], d["student"]["cpu"], d["student"]["paper"]

    def step(r: dict, bold: bool = False) -> str:
        m = sig(r["median_ms"])
        return f"{f'**{m}**' if bold else m} ({sig(r['p95_ms'])})"

    def both(f: Callable[[dict], str]) -> list[str]:
        return [f(cpu), f(paper)]

    rows = [
        ["expert, `obstacle_points=all` (paper-faithful)", step(e["all"]), ""],
        ["expert, `nearest` (default)", step(e["nearest"]), ""],
        ["student, torch eager, full k = 10 recomputation",
         *both(lambda s: step(s["torch_eager_full"]))],
        ["student, onnxruntime, full recomputation", *both(lambda s: step(s["onnx_full"]))],
        ["student, onnxruntime streaming (`Runtime`)",
         *both(lambda s: step(s["onnx_streaming"], bold=True))],
        ["streaming / expert `all`", *both(lambda s: sig(s["streaming_over_expert_all"], 2))],
        ["streaming / expert `nearest`",
         *both(lambda s: sig(s["streaming_over_expert_nearest"], 2))],
        ["arithmetic floor: encoder FLOPs / 1-thread GEMM rate "
         f"({sig(cpu['gemm_peak_gflops_beside_streaming'])} / "
         f"{sig(paper['gemm_peak_gflops_beside_streaming'])} GFLOP/s)",
         *both(lambda s: f"{sig(s['floor_ms'])} ({s['encoder_gflop_per_frame'] * 1e3:.0f} "
                         "MFLOP)")],
        ["streaming / arithmetic floor", *both(lambda s: f"**{sig(s['streaming_over_floor'])}**")],
        ["memory floor: weights / 1-thread L3 read rate "
         f"({cpu['weight_read_gb_s']:.0f} / {paper['weight_read_gb_s']:.0f} GB/s)",
         *both(lambda s: f"{sig(s['memory_floor_ms'], 2)} ({s['weights_mb']:.1f} MB)")],
    ]
    return markdown(("planner", f"CPU preset (width {cpu['encoder_width']})",
                     f"paper preset (width {paper['encoder_width']})"), rows)


def _bench_baselines(root: Path) -> str:
    b = load_benchmark("bench_baselines", root)
    names = {"student_streaming_onnx": "student, streaming (onnxruntime)",
             "ego": "EGO-style (map update included)",
             "navrl": "NavRL-style (map update and rays included)",
             "expert_nearest": "expert, nearest", "expert_all": "expert, all (paper)"}
    base = b["planners"]["student_streaming_onnx"]["median_ms"]
    rows = [[label, sig(b["planners"][k]["median_ms"]), sig(b["planners"][k]["p95_ms"]),
             sig(b["planners"][k]["median_ms"] / base)] for k, label in names.items()]
    rows += [[f"{planner}: {part}", sig(v["median_ms"]), sig(v["p95_ms"]), "-"]
             for planner in ("ego", "navrl") for part, v in b[f"{planner}_breakdown"].items()]
    return markdown(("step", "median (ms)", "p95 (ms)", "× student"), rows)


def _bench_ros2(root: Path) -> str:
    d = load_benchmark("bench_ros2", root)
    rows = [[f"`limits={'true' if key == 'limits_on' else 'false'}`", str(r["frames"]),
             sig(r["latency_ms_median"]), sig(r["latency_ms_p95"]),
             sig(d["runtime_step_ms_median"]), f"**{sig(r['added_to_runtime_step_ms_median'])}**"]
            for key, r in d["runs"].items()]
    rows += [[f"decoding one {name} image (before arrival)", "-", sig(ms), "-", "-", "-"]
             for name, ms in d["image_decode_ms_median"].items()]
    return markdown(("node setting", "frames", "arrival → published, median (ms)", "p95 (ms)",
                     "`Runtime.step` alone, median (ms)", "added (ms)"), rows)


def _bench_ros2_processes(root: Path) -> str:
    d = load_benchmark("bench_ros2", root)["across_processes"]
    rows = [[setting, str(r["frames"]), sig(r["latency_ms_median"]), sig(r["latency_ms_p95"]),
             sig(r["latency_ms_first"]), sig(r["latency_ms_max"])] for setting, r in d.items()]
    return markdown(("frames sent", "frames", "write → trajectory here, median (ms)",
                     "p95 (ms)", "first frame (ms)", "max (ms)"), rows)


def _runs(where: str) -> Callable[[Path], str]:
    """Each committed run under ``where`` (a results folder): outcomes and wall time (its
    ``machine.json``)."""
    def table(root: Path) -> str:
        base = Path(root) / where
        machine = json.loads((base / "machine.json").read_text())["runs"]
        rows = []
        for path in sorted(p.parent for p in base.glob("*/*/summary.json")):
            key = f"{path.parent.name}/{path.name}"
            s = json.loads((path / "summary.json").read_text())
            o = s["outcomes"]
            wall = machine.get(key, {}).get("wall_s")
            rows.append([f"`{key}`", str(s["trials"]), str(o["success"]), str(o["collision"]),
                         str(o["timeout"]), str(o["out_of_bounds"]),
                         "-" if wall is None else f"{wall:.0f}"])
        return markdown(("run", "trials", "success", "collision", "timeout", "out of bounds",
                         "wall (s)"), rows)
    return table


#: the shipped models whose provenance the training page's table reads
MODELS = (("pilot", "quadrotor", "pilot-quadrotor-cpu"),
          ("pilot-paper", "quadrotor", "pilot-paper-quadrotor-cpu"),
          ("pilot-s", "quadrotor", "pilot-s-quadrotor-cpu"),
          ("pilot-a", "quadrotor", "pilot-a-quadrotor-cpu"),
          ("pilot-h5", "quadrotor", "pilot-h5-quadrotor-cpu"),
          ("pilot-h15", "quadrotor", "pilot-h15-quadrotor-cpu"),
          ("pilot", "fixedwing", "pilot-fixedwing-cpu"),
          ("pilot-s", "fixedwing", "pilot-s-fixedwing-cpu"))


def _model_times(root: Path) -> str:
    """Each shipped student's stages and their wall time, from its provenance JSON
    (``src/pilot/models/<stem>.json``)."""
    rows = []
    for name, platform, stem in MODELS:
        d = load_json(f"src/pilot/models/{stem}.json", root)
        stores = d["dataset"] if isinstance(d["dataset"], list) else [d["dataset"]]
        collect = sum(s["collect_wall_s"] for s in stores)
        steps = sum(s["steps"] for s in stores)
        dagger = d.get("dagger")
        rounds = [] if dagger is None else [r for r in dagger["rounds"]
                                            if r["round"] <= dagger["shipped_round"]]
        dagger_s = sum(r["fly_s"] + r["train_s"] for r in rounds)
        total = collect + d["training"]["wall_s"] + dagger_s
        rows.append([f"`{name}` ({platform})", f"{len(stores)} × {stores[0]['episodes']}",
                     str(steps), f"{collect / 60:.1f}", str(d["training"]["epochs"]),
                     f"{d['training']['wall_s'] / 60:.1f}",
                     "-" if not rounds else f"{len(rounds)} ({dagger_s / 60:.1f} min)",
                     f"{total / 60:.0f}"])
    return markdown(("model", "stores × episodes", "steps", "collect (min)", "epochs",
                     "train (min)", "DAgger rounds", "total (min)"), rows)


# -- the tables -------------------------------------------------------------------------------

R = "results"
VAL5 = "lab/validation-seeds/validation-5000"
VAL6 = "lab/validation-seeds/validation-6000"
#: the label of the validation runs' ``pilot/`` (quadrotor): the generalist shipped until
#: 2026-12-22, kept as lab/candidates/pilot-varied-r2/
PREVIOUS = "`pilot-varied-r2` (shipped then)"
PILOT_PAPER = (f"{R}/pilot-paper", "PILOT (pilot-paper)")
PILOT_SEED1 = ("lab/paper-ablations/results/pilot-paper-seed1", "PILOT, training seed 1")
SHIPPED = (f"{R}/pilot", "pilot (shipped)")
EGO = (f"{R}/ego", "EGO-style (ours, Python)")
GEN = "lab/generalization/results"
FWD = "lab/fixedwing-dagger/results"
FGR = "lab/fixedwing-goal-radius/results"


def _validation(runs: Sequence[Run], arenas: Sequence[str], platform: str = "quadrotor",
                folder: str = VAL5, seed: int = 5000) -> Grid:
    return Grid(platform, tuple(arenas), tuple((f"{folder}/{d}", label) for d, label in runs),
                f"`--seed {seed}`")


def _walls_runs() -> tuple[Run, ...]:
    runs: list[Run] = [
        ("pilot", PREVIOUS),
        ("pilot-walls-r1", "+ DAgger in varied-walls, privileged labels, round 1"),
        ("pilot-walls-r2", "+ DAgger in varied-walls, privileged labels, round 2"),
        ("pilot-walls-seen-r1", "+ DAgger in varied-walls, seen labels, round 1"),
        ("pilot-walls-seen-r2", "+ DAgger in varied-walls, seen labels, round 2"),
        ("pilot-varied-seen", "varied scenes, seen demonstrations (round 0), Intel"),
        ("pilot-varied-seen-r1", "+ DAgger in varied, seen labels, round 1, Intel"),
        ("pilot-varied-seen-amd", "varied scenes, seen demonstrations (round 0), AMD"),
        ("pilot-varied-seen-amd-r1", "+ DAgger in varied, seen labels, round 1, AMD"),
        ("pilot-varied-seen-amd-r2", "+ DAgger in varied, seen labels, round 2, AMD"),
        ("pilot-varied-mirror-scratch", "varied scenes with mirror images (round 0), AMD"),
        ("pilot-varied-mirror-scratch-r1", "+ DAgger in varied, mirror images, round 1, AMD"),
        ("pilot-varied-mirror-scratch-r2", "+ DAgger in varied, mirror images, round 2, AMD"),
        ("pilot-varied-control", "its recipe re-run (round 0), AMD"),
        ("pilot-varied-control-r1", "+ DAgger in varied, round 1, AMD"),
        ("pilot-varied-control-r2", "+ DAgger in varied, round 2, AMD"),
        ("pilot-varied-seed1", "its recipe re-run, training seed 1 (round 0), AMD")]
    for s in (2, 3, 4, 5):
        runs += [(f"pilot-varied-seed{s}", f"its recipe re-run, training seed {s} (round 0), AMD"),
                 (f"pilot-varied-seed{s}-r1", "+ DAgger in varied, round 1, AMD"),
                 (f"pilot-varied-seed{s}-r2", "+ DAgger in varied, round 2, AMD"),
                 (f"pilot-varied-seed{s}-soup", "+ the weight average of rounds 0-2, AMD")]
    runs += [("pilot-varied-columns-seed0",
              "its recipe with column-band pooling, training seed 0 (round 0), AMD"),
             ("pilot-varied-opening-seed0",
              "its recipe with the opening head, training seed 0 (round 0), AMD")]
    for s in (0, 1, 2):
        runs.append((f"pilot-varied-walldemos-seed{s}",
                     f"varied + varied-walls demonstrations, training seed {s} (round 0), AMD"))
        rounds = (1, 2, "soup", 4) if s == 0 else (1, 2, "soup")
        for r in rounds:
            runs.append((f"pilot-varied-walldemos-seed{s}-{'soup' if r == 'soup' else f'r{r}'}",
                         "+ the weight average of rounds 0-2, AMD" if r == "soup"
                         else f"+ DAgger in varied, round {r}, AMD"))
    return tuple((f"{VAL5}/{d}", label) for d, label in runs)


def _dagger(*runs: tuple[str, str]) -> DaggerRounds:
    return DaggerRounds(tuple((name, f"{folder}/{name}.jsonl") for folder, name in runs))


TABLES: dict[str, Table] = {
    # -- the product: README.md, docs/, results/README.md ------------------------------------
    "headline": ByArena("quadrotor", QUADROTOR_ARENAS, (
        (f"{R}/expert", "sr", "expert"), (f"{R}/pilot", "sr_ci", "pilot (shipped) [95 % CI]"),
        (f"{R}/pilot", "ct", "pilot CT (ms)"), (f"{R}/pilot-paper", "sr", "pilot-paper"),
        ("paper", "MPC", "paper MPC"), ("paper", "PILOT", "paper PILOT"))),
    "expert": Full(tuple((f"{R}/expert", p, a, None) for p, arenas in (
        ("quadrotor", QUADROTOR_ARENAS), ("fixedwing", FIXEDWING_ARENAS + FIXEDWING_HARD))
        for a in arenas)),
    "student": Full(tuple((f"{R}/{d}", "quadrotor", a, label) for a in QUADROTOR_ARENAS
                          for d, label in (("pilot", "pilot (shipped)"),
                                           ("pilot-paper", "pilot-paper")))),
    "fixedwing_student": Full(tuple((f"{R}/{d}", "fixedwing", a, d) for a in FIXEDWING_ARENAS
                                    for d in ("pilot", "pilot-s"))),
    "straight": Full(((f"{R}/straight", "quadrotor", "sparse", None),)),
    "limits": ByRun("quadrotor", "dense", (
        (f"{R}/expert", "expert"), (f"{R}/pilot-paper-nolimits", "paper protocol, limits=false"),
        (f"{R}/pilot-paper", "paper protocol (limits projected)"),
        (f"{R}/pilot-noguard", "pilot (shipped, limits projected, guard off)"),
        (f"{R}/pilot", "pilot (shipped, limits projected, guard on)")),
        ("sr_ci", "ct", "over_speed", "over_accel"), "Dense, 100 trials"),
    "geofence": ByArena("quadrotor", QUADROTOR_ARENAS, (
        (f"{R}/pilot-noguard", "sr_ci", "pilot, guard=false"),
        (f"{R}/pilot-noguard", "outcomes", "collided / timed out / left"),
        (f"{R}/pilot-geofence", "sr_ci", "geofence=true, guard=false"),
        (f"{R}/pilot-geofence", "outcomes", "collided / timed out / left"),
        ("paper", "PILOT", "paper PILOT"))),
    "guard": ByArena("quadrotor", QUADROTOR_ARENAS + HELDOUT[1:], (
        (f"{R}/pilot-noguard", "sr_ci", "guard=false"),
        (f"{R}/pilot-noguard", "outcomes", "collided / timed out / left"),
        (f"{R}/pilot-noguard", "ct", "CT (ms)"),
        (f"{R}/pilot", "sr_ci", "guard on (shipped default)"),
        (f"{R}/pilot", "outcomes", "collided / timed out / left"),
        (f"{R}/pilot", "ct", "CT (ms)"),
        (f"{R}/pilot", "over_accel", "time over 4 m/s² (%)"),
        (f"{R}/pilot", "guard_repairs", "repairs / trial"),
        (f"{R}/pilot", "guard_brakes", "brakes / trial"))),
    "ego": BesidePaper("quadrotor", QUADROTOR_ARENAS, (EGO, PILOT_PAPER, SHIPPED),
                       ("EGO-Planner", "PILOT"),
                       ("sr_ci", "d2no", "tl", "ct", "outcomes", "ego_events")),
    "navrl": BesidePaper("quadrotor", QUADROTOR_ARENAS,
                         ((f"{R}/navrl", "NavRL-style (ours)"), EGO, PILOT_PAPER, SHIPPED),
                         ("NavRL", "EGO-Planner", "PILOT"),
                         ("sr_ci", "d2no", "tl", "ct", "outcomes", "navrl_events")),
    **{f"paper_{n}": Computed(_paper_part(n), (f"{R}/paper",))
       for n in ("table1", "table2", "table3", "table4", "table5", "table6")},
    "runs": Computed(_runs(R), (R,)),
    "model_times": Computed(_model_times, ("src/pilot/models",)),
    "arenas": Computed(_arenas),
    "grammar": Computed(_grammar),
    "heldout": Computed(_heldout, (R,)),
    **{f"robustness_{name}": Computed(_robustness(name), (f"{R}/robustness",))
       for name in ("wind", "drift", "compute", "scenes")},
    "grammar_student": Computed(_grammar_student, ("lab/grammar-student",)),
    "zarr_arrays": Computed(_zarr_arrays),
    "ros2_topics": Computed(_ros2_topics),
    **{name: Computed(_domains(packages)) for name, packages in DOMAIN_PAGES.items()},
    "domains_flags": Computed(_flag_domains),
    "calibration_fixedwing": Json(
        bench("calibrate_fixedwing"), lambda d: d["candidates"],
        (("density (per m²)", "{density_per_m2}"),
         ("radii (m)", lambda r, d: f"U[{r['radius_m'][0]:g}, {r['radius_m'][1]:g}]"),
         ("SR (%)", "{sr_pct:.0f}"), ("TL (m)", "{tl_m:.1f}"),
         ("TL over the straight line (m)", "{tl_excess_m:.1f}"), ("D2NO (m)", "{d2no_m:.2f}"))),
    "pipeline": Json(
        bench("bench_generalist"),
        lambda d: [*d["stages"], {"stage": "total", "wall_s": d["total_wall_s"]}],
        (("`pilot make pilot` stage", "{stage}"),
         ("wall (min)", lambda r, d: f"{r['wall_s'] / 60:.1f}"))),
    "bench_depth": Json(
        bench("bench_depth"), lambda d: d["depth"],
        (("resolution", "{resolution}"), ("PILOT render", "{pilot_render_ms:.3f} ms"),
         ("with noise", "{pilot_render_with_noise_ms:.3f} ms"),
         ("Embree", "{embree_ms:.2f} ms"),
         ("PILOT rays/s", lambda r, d: f"{r['pilot_rays_per_s'] / 1e6:.1f} M"),
         ("Embree rays/s", lambda r, d: f"{r['embree_rays_per_s'] / 1e6:.1f} M"),
         ("speed-up", "{speedup_vs_embree:.1f}×"),
         ("Embree mesh error",
          lambda r, d: f"{r['embree_mesh_max_abs_depth_error_m'] * 1e3:.1f} mm"))),
    "bench_episode": Json(
        bench("bench_episode"), lambda d: d["cases"],
        (("platform / vehicle", lambda r, d: (
            f"{r['platform']}, {r['mode'].replace('_', ' ')}" if r["mode"] else r["platform"])
            + f" ({r['physics_steps_per_plan']:.0f} physics steps)"),
         ("loop ms per plan", "{loop_overhead_ms_per_plan:.2f}"),
         ("depth render", "{render_ms_per_plan:.2f}"),
         ("vehicle physics", "{vehicle_physics_ms_per_plan:.2f}"),
         ("SDF checks", "{sdf_ms_per_plan:.2f}"), ("other", "{other_ms_per_plan:.2f}"),
         ("simulated s per wall s", "{simulated_s_per_wall_s:.0f}"))),
    "bench_expert": Json(
        bench("bench_expert"), lambda d: d["cases"],
        (("case", "{case}"), ("arena", "{platform} {arena}"),
         ("plans", "{plans}"), ("step median (ms)", lambda r, d: sig(r["step_ms_median"])),
         ("step p95 (ms)", lambda r, d: sig(r["step_ms_p95"])),
         ("× nearest", lambda r, d: f"{r['step_ms_median'] / d['cases'][0]['step_ms_median']:.1f}"),
         ("planning wall (s)", "{wall_s:.1f}"), ("QP builds", "{qp_builds}"),
         ("OSQP iterations median", "{osqp_iterations_median:.0f}"),
         ("p95", "{osqp_iterations_p95:.0f}"),
         ("obstacle rows median", "{obstacle_slots_per_step_median:.0f}"),
         ("fallbacks", "{fallbacks}"))),
    "bench_collect": Json(
        bench("bench_collect"), lambda d: [dict(r, key=k) for k, r in d["runs"].items()],
        (("workers", lambda r, d: r["key"].split("_")[-1]), ("episodes", "{episodes}"),
         ("wall (s)", "{wall_s:.1f}"), ("episodes/min", "{episodes_per_min:.0f}"),
         ("steps/s", "{steps_per_s:.0f}"),
         ("× 1 worker",
          lambda r, d: f"{r['steps_per_s'] / d['runs']['workers_1']['steps_per_s']:.2f}"),
         ("expert", lambda r, d: f"{r['share_expert'] * 100:.0f} %"),
         ("depth render", lambda r, d: f"{r['share_render'] * 100:.0f} %"),
         ("physics, SDF, log", lambda r, d: f"{r['share_physics'] * 100:.0f} %"),
         ("kB per step", lambda r, d: f"{r['bytes_per_step'] / 1e3:.1f}"))),
    "bench_train": Json(
        bench("bench_train"), lambda d: d["runs"],
        (("preset", "{preset}"),
         ("precision", lambda r, d: "bf16 autocast" if r["bf16"] else "float32"),
         ("parameters", lambda r, d: f"{r['parameters'] / 1e6:.2f} M"),
         ("median step (s)", "{median_step_s:.3f}"), ("samples/s", "{samples_per_s:.1f}"))),
    "bench_startup": Json(
        bench("bench_startup"),
        lambda d: [dict(r, statement=s) for s, r in d["cold_start"].items()],
        (("statement", "`{statement}`"), ("wall (s)", "{s_median:.2f}"),
         ("pilot modules loaded", "{pilot_modules}"),
         ("torch loaded", lambda r, d: "yes" if r["torch"] else "no")),
        head=lambda d: (f"statement (fresh interpreter, median of {d['repeats']})", "wall (s)",
                        "pilot modules loaded", "torch loaded")),
    "bench_startup_step": Json(
        bench("bench_startup"),
        lambda d: [{"backend": b, "us": us}
                   for b, us in d["student_step"]["plan_us_median"].items()],
        (("backend", "`{backend}`"), ("`plan` median (µs)", "{us:.0f}"),
         ("× onnx", lambda r, d: f"{r['us'] / d['student_step']['plan_us_median']['onnx']:.2f}")),
        head=lambda d: (f"backend ({d['student_step']['steps']} recorded steps)",
                        "`plan` median (µs)", "× onnx")),
    "bench_load_paths": Json(
        bench("bench_load"),
        lambda d: [{"path": path, "setting": tag, **{load: runs[load][path] for load in runs}}
                   for path in d["paths"]["serial"]["idle"]
                   for tag, runs in d["paths"].items()],
        (("path", lambda r, d: LOAD_PATHS[r["path"]]),
         ("kernels", lambda r, d: LOAD_SETTINGS[r["setting"]]),
         ("idle", lambda r, d: sig(r["idle"])), ("busy", lambda r, d: sig(r["busy"])),
         ("beside numba", lambda r, d: sig(r["numba"])),
         ("busy / idle", lambda r, d: f"{r['busy'] / r['idle']:.2f}"),
         ("numba / idle", lambda r, d: f"{r['numba'] / r['idle']:.2f}"))),
    "bench_load_crossover": Json(
        bench("bench_load"),
        lambda d: [{"kernel": kernel, **row, "busy": busy, "numba": numba}
                   for kernel, rows in d["crossover"]["idle"].items()
                   for row, busy, numba in zip(rows, d["crossover"]["busy"][kernel],
                                               d["crossover"]["numba"][kernel], strict=True)],
        (("kernel", "{kernel}"),
         ("size", lambda r, d: r.get("resolution", str(r["size"]))),
         ("serial idle", lambda r, d: sig(r["serial_ms"])),
         ("parallel idle", lambda r, d: sig(r["parallel_ms"])),
         ("parallel busy", lambda r, d: sig(r["busy"]["parallel_ms"])),
         ("serial beside numba", lambda r, d: sig(r["numba"]["serial_ms"])),
         ("parallel beside numba", lambda r, d: sig(r["numba"]["parallel_ms"])),
         ("crossover", lambda r, d: "◀" if d["crossover_size"][r["kernel"]] == r["size"]
          else ""))),
    "bench_navrl_env": Json(
        bench("bench_navrl_env"),
        lambda d: [{"case": "`NavRLEnv`, one scene at a time", "scenes": 1,
                    "total": d["single"]["steps_per_s"]},
                   {"case": "`NavRLVectorEnv`, stepped together",
                    "scenes": d["vector"]["scenes"], "total": d["vector"]["steps_per_s"]},
                   *({"case": "`pilot train-rl` loop, {epochs} epochs × {n} minibatches of "
                              "{batch_size}".format(**t["settings"], n=t["settings"]["envs"]
                                                    * t["settings"]["n_steps"]
                                                    // t["settings"]["batch_size"]),
                      "scenes": t["settings"]["envs"], "total": t["steps_per_s"],
                      "collect": t["collect_steps_per_s"], "update": t["update_steps_per_s"]}
                     for t in d["train"])],
        (("case", "{case}"), ("scenes", "{scenes}"), ("env steps/s", "{total:,.0f}"),
         ("collection only", lambda r, d: f"{r['collect']:,.0f}" if "collect" in r else "-"),
         ("PPO update only", lambda r, d: f"{r['update']:,.0f}" if "update" in r else "-"))),
    "bench_latency": Computed(_bench_latency, ("benchmarks/results",)),
    "bench_baselines": Computed(_bench_baselines, ("benchmarks/results",)),
    "bench_ros2": Computed(_bench_ros2, ("benchmarks/results",)),
    "bench_ros2_processes": Computed(_bench_ros2_processes, ("benchmarks/results",)),
    # -- the lab: lab/<experiment>/README.md ----------------------------------------------
    "generalization": ByArena("quadrotor", QUADROTOR_ARENAS, (
        *((f, "sr_ci", label) for f, label in (
            (f"{R}/pilot-paper", "paper protocol"),
            (f"{GEN}/pilot-paper-dagger", "paper + 3 DAgger rounds"),
            (f"{GEN}/pilot-varied", "varied scenes"),
            (f"{GEN}/pilot-varied-r2", "varied + 2 rounds (shipped before)"),
            (f"{GEN}/pilot-dagger-r5", "varied + 5 rounds"),
            (f"{GEN}/pilot-walldemos-seed2-r0", "varied + walls scenes"),
            (f"{R}/pilot-noguard", "varied + walls + 1 round (shipped; guard off)"))),
        ("paper", "PILOT", "paper PILOT"))),
    "generalization_dagger": _dagger(("lab/generalization/dagger", "paper"),
                                     ("lab/generalization/dagger", "varied")),
    "geofence_previous": ByArena("quadrotor", QUADROTOR_ARENAS, (
        (f"{GEN}/pilot-varied-r2", "sr_ci", "pilot-varied-r2"),
        (f"{GEN}/pilot-varied-r2", "outcomes", "collided / timed out / left"),
        ("lab/geofence/results/pilot-varied-r2-geofence", "sr_ci", "geofence=true"),
        ("lab/geofence/results/pilot-varied-r2-geofence", "outcomes",
         "collided / timed out / left"))),
    "ablation_s": BesidePaper("quadrotor", QUADROTOR_ARENAS, (
        (f"{R}/expert", "MPC (expert)"), PILOT_PAPER, PILOT_SEED1, (f"{R}/pilot-s", "PILOT-S")),
        ("MPC", "PILOT", "PILOT-S")),
    "ablation_history": BesidePaper("quadrotor", SEVERAL, (
        (f"{R}/pilot-h5", "PILOT-H5"), PILOT_PAPER, PILOT_SEED1, (f"{R}/pilot-h15", "PILOT-H15")),
        ("PILOT-H5", "PILOT", "PILOT-H15")),
    "ablation_acceleration": BesidePaper(
        "quadrotor", SEVERAL, (PILOT_PAPER, PILOT_SEED1, (f"{R}/pilot-a", "PILOT-A")),
        ("PILOT", "PILOT-A"), ("sr_ci", "d2no", "tl", "ct", "smoothness")),
    "fixedwing_students": BesidePaper("fixedwing", FIXEDWING_ARENAS, (
        (f"{R}/expert", "MPC (expert)"), (f"{R}/pilot", "PILOT"),
        (f"{FGR}/pilot-g18-seed1", "PILOT, training seed 1"), (f"{R}/pilot-s", "PILOT-S"),
        (f"{FGR}/pilot-s-g18-seed1", "PILOT-S, training seed 1"),
        (f"{FGR}/pilot-g1", "PILOT, goal at 1 m"),
        ("lab/paper-ablations/results/pilot-paper-seed1", "PILOT, goal at 1 m, training seed 1"),
        (f"{FGR}/pilot-s-g1", "PILOT-S, goal at 1 m")),
        ("MPC", "PILOT", "PILOT-S"), ("sr_ci", "d2no", "tl", "ct", "stall")),
    "fixedwing_dagger": Grid("fixedwing", FIXEDWING_ARENAS, (
        (f"{FGR}/pilot-g1", "PILOT, 1 m, shipped before"),
        *((f"{FWD}/pilot-fwdagger-r{r}", f"PILOT, 1 m + DAgger {r}") for r in (1, 2, 3)),
        (f"{FWD}/pilot-approach", "PILOT, 1 m + approaches"),
        (f"{R}/pilot", "PILOT, 18 m, shipped"),
        (f"{FWD}/pilot-g18-fwdagger-r2", "PILOT, 18 m + DAgger 2"),
        (f"{FGR}/pilot-s-g1", "PILOT-S, 1 m, shipped before"),
        *((f"{FWD}/pilot-s-fwdagger-r{r}", f"PILOT-S, 1 m + DAgger {r}") for r in (1, 2, 3)),
        (f"{FWD}/pilot-s-approach", "PILOT-S, 1 m + approaches"),
        (f"{R}/pilot-s", "PILOT-S, 18 m, shipped")), "SR (%) [95 % CI]", "sr_ci", paper_row=True),
    "fixedwing_dagger_rounds": _dagger(*(("lab/fixedwing-dagger/dagger", n) for n in (
        "fixedwing-pilot", "fixedwing-pilot-s", "fixedwing-pilot-g18"))),
    "fixedwing_goal_validation": _validation(
        (("pilot-g1", "PILOT, goal at 1 m (shipped then)"), ("pilot", "PILOT, goal at 18 m"),
         ("pilot-s-g1", "PILOT-S, goal at 1 m (shipped then)"),
         ("pilot-s", "PILOT-S, goal at 18 m")), ("dense",), "fixedwing"),
    "ego_variants": BesidePaper("quadrotor", QUADROTOR_ARENAS, (
        EGO, *((f"lab/ego-tuning/results/{d}", label) for d, label in (
            ("ego-inflate2", "EGO-style, 2-voxel inflation"),
            ("ego-strict", "EGO-style, norm limits (strict_limits)"),
            ("ego-radius25", "EGO-style, vehicle radius 0.25 m"),
            ("ego-pool200", "EGO-style, A* pool 200 (±10 m)"),
            ("ego-cap200k", "EGO-style, A* cap 200 000 expansions")))),
        ("EGO-Planner",), ("sr_ci", "d2no", "tl", "ct", "outcomes", "ego_events"),
        only={"lab/ego-tuning/results/ego-pool200": ("narrow_gap",),
              "lab/ego-tuning/results/ego-cap200k": ("narrow_gap",),
              "lab/ego-tuning/results/ego-radius25": QUADROTOR_ARENAS[:5]}),
    "navrl_variants": BesidePaper("quadrotor", QUADROTOR_ARENAS, (
        ("lab/navrl-inflation/results/navrl-1e6", "NavRL-style (ours, 10⁶ steps)"),
        ("lab/navrl-inflation/results/navrl-inflate0", "NavRL-style, map inflation 0"),
        ("lab/navrl-inflation/results/navrl-inflate0-noshield",
         "NavRL-style, map inflation 0, no shield")),
        ("NavRL",), ("sr_ci", "d2no", "tl", "ct", "outcomes", "navrl_events")),
    "navrl_scale_validation": ByArena("quadrotor", QUADROTOR_ARENAS, (
        (f"{VAL5}/navrl-1e6", "sr_ci", "shipped before (10⁶ steps)"),
        (f"{VAL5}/navrl-batch", "sr_ci", "candidate (6.5 × 10⁶)"),
        (f"{VAL5}/navrl-1e6", "outcomes", "before: collided / timed out / left"),
        (f"{VAL5}/navrl-batch", "outcomes", "candidate: collided / timed out / left"))),
    "navrl_scale_inflation": BesidePaper("quadrotor", QUADROTOR_ARENAS, (
        ("lab/navrl-inflation/results/navrl-1e6", "NavRL-style, 10⁶ steps (shipped before)"),
        (f"{R}/navrl", "NavRL-style, 6.5 × 10⁶ (shipped)"),
        ("lab/navrl-scale/results/navrl-batch-inflate0", "… map inflation 0")),
        ("NavRL",), ("sr_ci", "d2no", "tl", "outcomes", "navrl_events")),
    "varied_level": ByArena("quadrotor", QUADROTOR_ARENAS, (
        (f"{GEN}/pilot-varied", "sr_ci", "varied scenes"),
        ("lab/varied-level/results/pilot-varied-level", "sr_ci", "varied-level scenes"))),
    "seen_expert": ByArena("quadrotor", ("narrow_gap",), (
        (f"{GEN}/pilot-varied", "sr_ci", "varied scenes, privileged demonstrations"),
        ("lab/seen-expert/results/pilot-varied-seen", "sr_ci",
         "varied scenes, seen demonstrations"))),
    "seen_dagger_rounds": _dagger(("lab/seen-expert/dagger", "varied-seen")),
    "walls_dagger_rounds": _dagger(("lab/walls-dagger/dagger", "varied-walls"),
                                   ("lab/walls-dagger/dagger", "varied-walls-seen")),
    "narrow_gap_validation": ByRun("quadrotor", "narrow_gap", _walls_runs(),
                                   ("sr", "outcomes"), "Narrow Gap, `--seed 5000`"),
    "mirror": _validation(
        (("pilot", PREVIOUS), ("pilot-varied-mirror", "fine-tuned with mirror images"),
         ("pilot-varied-nomirror", "fine-tuned without them (control)")),
        ("moderate", "dense", "tilted", "cube", "narrow_gap")),
    "mirror_dagger_rounds": _dagger(("lab/mirror/dagger", "varied-mirror"),
                                    ("lab/mirror/dagger", "varied-control")),
    "soup": _validation((("pilot", PREVIOUS), *(row for s in (2, 3) for row in (
        (f"pilot-varied-seed{s}-r2", f"training seed {s}, round 2"),
        (f"pilot-varied-seed{s}-soup", f"training seed {s}, soup of rounds 0-2")))),
        QUADROTOR_ARENAS),
    "spread_dagger_rounds": _dagger(*(("lab/recipe-spread/dagger", f"varied-seed{s}")
                                      for s in (2, 3, 4, 5))),
    "symmetric": _validation((("pilot", PREVIOUS),
                              ("pilot-symmetric", "the same, `symmetric=true`")),
                             QUADROTOR_ARENAS),
    "symmetric_fixedwing": _validation((("pilot", "shipped `pilot`"),
                                        ("pilot-symmetric", "the same, `symmetric=true`")),
                                       FIXEDWING_ARENAS, "fixedwing"),
    "guard_validation": _validation((("pilot", "shipped `pilot`"),
                                     ("pilot-guard", "the same, `guard=true`")),
                                    QUADROTOR_ARENAS + HELDOUT[1:],
                                    folder="lab/depth-guard/validation"),
    "clearance_validation": _validation((("expert-unchecked", "expert (default: no check)"),
                                         ("expert", "`clearance_check_m=0.05`")),
                                        QUADROTOR_ARENAS + HELDOUT,
                                        folder="lab/expert-clearance/validation"),
    "geofence_validation": _validation((("pilot", PREVIOUS),
                                        ("pilot-geofence", "the same, `geofence=true`")),
                                       ("cube", "narrow_gap")),
    "walldemos": _validation((("pilot", PREVIOUS),
                              ("pilot-varied-walldemos-seed0-r2",
                               "wall demonstrations + 2 DAgger rounds"),
                              ("pilot-varied-walldemos-seed0-r4",
                               "wall demonstrations + 4 DAgger rounds")), QUADROTOR_ARENAS),
    "fresh_seeds": _validation((("pilot", PREVIOUS),
                                ("pilot-varied-walldemos-seed2-r1",
                                 "wall demonstrations, seed 2, + 1 DAgger round (shipped since)")),
                               QUADROTOR_ARENAS, folder=VAL6, seed=6000),
    "walldemos_dagger_rounds": _dagger(*(("lab/wall-demos/dagger", f"varied-walldemos-seed{s}")
                                         for s in (0, 1, 2))),
}


# -- the docs ---------------------------------------------------------------------------------

def doc_files(root: Path = ROOT) -> list[Path]:
    """README.md, results/README.md, every docs/*.md and every lab/**/README.md."""
    root = Path(root)
    return [p for p in (root / "README.md", root / "results" / "README.md",
                        *sorted((root / "docs").glob("*.md")),
                        *sorted((root / "lab").glob("**/README.md"))) if p.exists()]


def product_files(root: Path = ROOT) -> list[Path]:
    """The product's pages: those of :func:`doc_files` outside ``lab/``."""
    return [p for p in doc_files(root) if "lab" not in p.relative_to(root).parts[:1]]


def render(name: str, root: Path = ROOT) -> str:
    """The body of block ``name``: the table with a blank line either side."""
    if name not in TABLES:
        raise KeyError(f"no table named {name!r} (known: {', '.join(TABLES)})")
    return "\n" + TABLES[name].render(Path(root)) + "\n"


def blocks(text: str) -> Iterator[tuple[str, str]]:
    """(name, body) of each generated block in ``text``."""
    for m in BLOCK.finditer(text):
        yield m.group(2), m.group(3)


def rewrite(text: str, root: Path = ROOT) -> str:
    """``text`` with every known block's body rendered afresh (unknown ones left as they
    are: :func:`stale_blocks` names them)."""
    def fresh(m: re.Match) -> str:
        if m.group(2) not in TABLES:
            return m.group(0)
        return m.group(1) + render(m.group(2), root) + m.group(4)

    return BLOCK.sub(fresh, text)


def stale_blocks(root: Path = ROOT) -> list[str]:
    """``file: table`` for each block that differs from its rendering or names no table."""
    root = Path(root)
    out = []
    for path in doc_files(root):
        for name, body in blocks(path.read_text()):
            try:
                fresh = render(name, root)
            except KeyError:
                fresh = None
            if body != fresh:
                out.append(f"{path.relative_to(root)}: {name}")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tools/tables.py",
                                     description="render the generated tables of README.md, "
                                                 "docs/ and lab/ from their files")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 naming every block that differs")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository root")
    args = parser.parse_args(argv)
    if args.check:
        stale = stale_blocks(args.root)
        for entry in stale:
            print(f"stale table: {entry}", file=sys.stderr)
        return 1 if stale else 0
    unknown = 0
    for path in doc_files(args.root):
        text = path.read_text()
        fresh = rewrite(text, args.root)
        if fresh != text:
            path.write_text(fresh)
            print(f"rewrote {path.relative_to(args.root)}")
        for name, _ in blocks(fresh):
            if name not in TABLES:
                unknown += 1
                print(f"unknown table: {path.relative_to(args.root)}: {name}", file=sys.stderr)
    return 1 if unknown else 0


if __name__ == "__main__":
    sys.exit(main())
