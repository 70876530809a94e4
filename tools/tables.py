"""Every table of the docs, rendered from committed files, and a check that the docs agree.

The sources: ``results/<planner>/<platform>_<arena>/summary.json`` (one evaluation run each,
with its ``config.json``; ``results/machine.json`` holds the machine and each run's wall
time), ``benchmarks/results/*.json``, the paper's Table III and VI (:data:`PAPER`) and a few
of the code's own constants (the arenas, the demonstration schema).

A generated table sits in ``README.md`` or ``docs/*.md`` between two markers::

    <!-- table: expert -->

    | … |

    <!-- /table -->

``python -m pilot.eval.tables`` rewrites every such block in place from the files;
``python -m pilot.eval.tables --check`` writes nothing and exits 1, naming each block that
differs from what the files give (or that names no known table, which a rewrite leaves as
it is and also exits 1 for). The tests run the check,
and also fail on any markdown table outside a block, so no figure in the docs goes stale
silently.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from pilot.eval.metrics import wilson
from pilot.eval.paper_numbers import PAPER
from pilot.eval.report import arena_label, table_markdown

#: the repository root of a source checkout (src/pilot/eval/tables.py → four levels up)
ROOT = Path(__file__).resolve().parents[3]
QUADROTOR_ARENAS = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap")
FIXEDWING_ARENAS = ("sparse", "moderate", "dense")
FIXEDWING_HARD = ("sparse-hard", "moderate-hard", "dense-hard")  # the first wave's
STUDENT = "pilot"  # the shipped student's directory under results/
#: the label of ``results/validation-*/pilot/``'s quadrotor runs: the generalist shipped as
#: ``pilot`` until 2026-12-22, kept as ``results/candidates/pilot-varied-r2/`` (its
#: evaluation-seed runs: ``results/pilot-varied-r2/``)
PREVIOUS = "`pilot-varied-r2` (shipped then)"

BLOCK = re.compile(r"(<!-- table: ([\w-]+) -->\n)(.*?)(<!-- /table -->)", re.S)


# -- reading the files ------------------------------------------------------------------------

def run_dir(planner: str, platform: str, arena: str, root: Path = ROOT) -> Path:
    """Where one committed run lives."""
    return Path(root) / "results" / planner / f"{platform}_{arena}"


def load_summary(planner: str, platform: str, arena: str, root: Path = ROOT) -> dict[str, Any]:
    """A committed run's ``summary.json`` (a missing file raises FileNotFoundError)."""
    return json.loads((run_dir(planner, platform, arena, root) / "summary.json").read_text())


def committed_runs(root: Path = ROOT) -> list[Path]:
    """Every committed run directory (those holding a ``summary.json``), sorted."""
    return sorted(p.parent for p in (Path(root) / "results").glob("*/*/summary.json"))


def load_machine(root: Path = ROOT) -> dict[str, Any]:
    return json.loads((Path(root) / "results" / "machine.json").read_text())


def load_benchmark(name: str, root: Path = ROOT) -> dict[str, Any]:
    return json.loads((Path(root) / "benchmarks" / "results" / f"{name}.json").read_text())


# -- formatting -------------------------------------------------------------------------------

def sig(x: float | None, digits: int = 3) -> str:
    """``x`` to ``digits`` significant figures, trailing zeros kept (2.70), no exponent."""
    if x is None:
        return "-"
    if abs(x) >= 10 ** (digits - 1):
        return f"{x:.0f}"
    return f"{x:#.{digits}g}".rstrip(".")


def _f3(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def _table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _relabel(summary: dict[str, Any], planner: str | None = None) -> dict[str, Any]:
    """A copy whose arena (and planner) read as the docs name them in ``table_markdown``."""
    out = dict(summary, arena=arena_label(summary["platform"], summary["arena"]))
    if planner is not None:
        out["planner"] = planner
    return out


# -- the tables -------------------------------------------------------------------------------

def table_expert(root: Path = ROOT) -> str:
    """The expert (``nearest``) in the twelve arenas: every metric, as ``table_markdown``."""
    runs = [("quadrotor", a) for a in QUADROTOR_ARENAS]
    runs += [("fixedwing", a) for a in FIXEDWING_ARENAS + FIXEDWING_HARD]
    return table_markdown([_relabel(load_summary("expert", p, a, root)) for p, a in runs])


def table_student(root: Path = ROOT) -> str:
    """The two shipped students (onnx backend) in the six quadrotor arenas, every metric."""
    return table_markdown([_relabel(load_summary(d, "quadrotor", a, root), label)
                           for a in QUADROTOR_ARENAS
                           for d, label in ((STUDENT, "pilot (shipped)"),
                                            ("pilot-paper", "pilot-paper"))])


def table_straight(root: Path = ROOT) -> str:
    """The harness check: ``straight`` on quadrotor Sparse."""
    return table_markdown([load_summary("straight", "quadrotor", "sparse", root)])


def _paper_rows(platform: str, arena: str, ours: Sequence[tuple[str, dict]],
                paper: Sequence[str], interval: bool = False,
                extra: Callable[[dict | None], list[str]] | None = None) -> list[list[str]]:
    """One arena's rows: ours (SR with its 95 % interval when ``interval``), then the
    paper's; ``extra`` adds columns (None for a paper row)."""
    more = extra or (lambda s: [])
    rows = [[name, sr_interval(s) if interval else f"{s['sr']:.0f}", _f3(s["d2no"]),
             _f3(s["tl"]), _f3(s["ct_ms"]), *more(s)] for name, s in ours]
    for algorithm in paper:
        sr, d2no, tl, ct = PAPER[platform][arena][algorithm]
        rows.append([f"paper {algorithm}", f"{sr:.0f}", _f3(d2no), _f3(tl), _f3(ct),
                     *more(None)])
    label = arena_label(platform, arena)
    return [[label if i == 0 else "", *row] for i, row in enumerate(rows)]


HEAD = ("Evaluation arenas", "Algorithms", "SR (%)", "D2NO (m)", "TL (m)", "CT (ms)")


def table_headline(root: Path = ROOT) -> str:
    """Quadrotor, six arenas, SR: our expert, the shipped generalist (with its 95 % interval
    and CT) and the paper-protocol student beside the paper's MPC and PILOT (Table III)."""
    rows = []
    for a in QUADROTOR_ARENAS:
        expert = load_summary("expert", "quadrotor", a, root)
        shipped = load_summary(STUDENT, "quadrotor", a, root)
        paper_protocol = load_summary("pilot-paper", "quadrotor", a, root)
        rows.append([arena_label("quadrotor", a), f"{expert['sr']:.0f}", sr_interval(shipped),
                     _f3(shipped["ct_ms"]), f"{paper_protocol['sr']:.0f}",
                     f"{PAPER['quadrotor'][a]['MPC'][0]:.0f}",
                     f"{PAPER['quadrotor'][a]['PILOT'][0]:.0f}"])
    return _table(("Evaluation arenas", "expert", "pilot (shipped) [95 % CI]",
                   "pilot CT (ms)", "pilot-paper", "paper MPC", "paper PILOT"), rows)


def table_quadrotor_paper(root: Path = ROOT) -> str:
    """Quadrotor, six arenas: our expert and both shipped students beside the paper's MPC
    and PILOT (Table III), with D2NO, TL and CT."""
    rows = []
    for a in QUADROTOR_ARENAS:
        ours = [(label, load_summary(d, "quadrotor", a, root))
                for d, label in (("expert", "expert"), (STUDENT, "pilot (shipped)"),
                                 ("pilot-paper", "pilot-paper"))]
        rows += _paper_rows("quadrotor", a, ours, ("MPC", "PILOT"))
    return _table(HEAD, rows)


HEAD_CI = ("Evaluation arenas", "Algorithms", "SR (%) [95 % CI]", "D2NO (m)", "TL (m)",
           "CT (ms)")


def _ablation(platform: str, arenas: Sequence[str], runs: Sequence[tuple[str, str]],
              paper: Sequence[str], root: Path, extra_head: Sequence[str] = (),
              extra: Callable[[dict | None], list[str]] | None = None) -> str:
    """Our runs ``(results directory, label)`` beside the paper's rows, in each arena."""
    rows = []
    for a in arenas:
        ours = [(label, load_summary(d, platform, a, root)) for d, label in runs]
        rows += _paper_rows(platform, a, ours, paper, interval=True, extra=extra)
    return _table((*HEAD_CI, *extra_head), rows)


#: the paper-protocol students: PILOT is the shipped pilot-paper (k = 10); each ablation is
#: trained as it was, on the same command's demonstrations
PILOT_PAPER = ("pilot-paper", "PILOT (pilot-paper)")
#: the same recipe with training seed 1 (configs/pilot-seed1-cpu.yaml, and for the fixed-wing
#: configs/pilot-fixedwing-seed1-cpu.yaml; not shipped): where an ordering of the paper does
#: not reproduce, the issue asks for a second training seed
PILOT_SEED1 = ("pilot-paper-seed1", "PILOT, training seed 1")


def table_ablation_s(root: Path = ROOT) -> str:
    """Table III's MPC, PILOT and PILOT-S rows: ours beside the paper's."""
    return _ablation("quadrotor", QUADROTOR_ARENAS,
                     (("expert", "MPC (expert)"), PILOT_PAPER, PILOT_SEED1,
                      ("pilot-s", "PILOT-S")),
                     ("MPC", "PILOT", "PILOT-S"), root)


def table_ablation_history(root: Path = ROOT) -> str:
    """Table IV: the history length k = 5, 10, 15 in Sparse, Moderate and Dense."""
    return _ablation("quadrotor", ("sparse", "moderate", "dense"),
                     (("pilot-h5", "PILOT-H5"), PILOT_PAPER, PILOT_SEED1,
                      ("pilot-h15", "PILOT-H15")),
                     ("PILOT-H5", "PILOT", "PILOT-H15"), root)


def _smoothness(s: dict | None) -> list[str]:
    if s is None:
        return ["-", "-", "-", "-"]
    return [sig(s["ths_mean"]), sig(s["ths_var"]), sig(s["tcs_mean"]), sig(s["tcs_var"])]


def table_ablation_acceleration(root: Path = ROOT) -> str:
    """Table V: PILOT against PILOT-A (accelerations instead of control points), with THS
    and TCS (the paper gives those only as a figure)."""
    return _ablation("quadrotor", ("sparse", "moderate", "dense"),
                     (PILOT_PAPER, PILOT_SEED1, ("pilot-a", "PILOT-A")), ("PILOT", "PILOT-A"),
                     root,
                     ("THS μ", "THS σ²", "TCS μ", "TCS σ²"), _smoothness)


def _events(s: dict | None) -> list[str]:
    """The failures (collisions / timeouts / out of bounds) and, per trial, the ego
    planner's emergency stops, failed replan attempts and A* failures."""
    if s is None or "events" not in s:
        return ["-", "-", "-", "-"]
    e, n, o = s["events"], s["trials"], s["outcomes"]
    return [f"{o['collision']} / {o['timeout']} / {o['out_of_bounds']}",
            *(f"{e.get(k, 0) / n:.2f}" for k in ("emergency_stop", "replan_failed",
                                                 "astar_failed"))]


EGO_RUNS = (("ego", "EGO-style (ours, Python)"),
            ("ego-inflate2", "EGO-style, 2-voxel inflation"),
            ("ego-strict", "EGO-style, norm limits (strict_limits)"),
            ("ego-radius25", "EGO-style, vehicle radius 0.25 m"),
            ("ego-pool200", "EGO-style, A* pool 200 (±10 m)"),
            ("ego-cap200k", "EGO-style, A* cap 200 000 expansions"), PILOT_PAPER,
            (STUDENT, "pilot (shipped)"))


#: runs flown in some arenas only (the A* tests are Narrow Gap questions; the radius one asks
#: about the arenas where ours beats the paper's EGO)
EGO_ARENAS = {"ego-pool200": ("narrow_gap",), "ego-cap200k": ("narrow_gap",),
              "ego-radius25": QUADROTOR_ARENAS[:5]}


def table_ego(root: Path = ROOT) -> str:
    """The EGO-style baseline (``ego``, Python + numba; and with its inflation covering the
    vehicle) in the six quadrotor arenas beside our paper-protocol and shipped students and
    the paper's EGO-Planner (C++) and PILOT."""
    rows = []
    for a in QUADROTOR_ARENAS:
        ours = [(label, load_summary(d, "quadrotor", a, root)) for d, label in EGO_RUNS
                if a in EGO_ARENAS.get(d, (a,))]
        rows += _paper_rows("quadrotor", a, ours, ("EGO-Planner", "PILOT"), interval=True,
                            extra=_events)
    return _table((*HEAD_CI, "collided / timed out / left", "emergency stops / trial",
                   "failed replans / trial", "A* failures / trial"), rows)


def _navrl_events(s: dict | None) -> list[str]:
    """The failures and, per trial, the navrl planner's gated-off steps (straight at the
    goal), shield solves and shield failures."""
    keys = ("direct", "shield", "shield_failed")
    if s is None or "events" not in s:
        return ["-", "-", "-", "-"]
    e, n, o = s["events"], s["trials"], s["outcomes"]
    counts = [f"{e.get(k, 0) / n:.1f}" for k in keys] if s.get("planner") == "navrl" \
        else ["-"] * len(keys)
    return [f"{o['collision']} / {o['timeout']} / {o['out_of_bounds']}", *counts]


NAVRL_RUNS = (("navrl", "NavRL-style (ours)"),
              ("navrl-inflate0", "NavRL-style, map inflation 0"),
              ("navrl-inflate0-noshield", "NavRL-style, map inflation 0, no shield"),
              ("ego", "EGO-style (ours, Python)"), PILOT_PAPER, (STUDENT, "pilot (shipped)"))


def table_navrl(root: Path = ROOT) -> str:
    """The NavRL-style baseline (``navrl``: NavRL's map inflation, and none, with and
    without its shield) in the six
    quadrotor arenas beside our EGO-style baseline and students and the paper's NavRL,
    EGO-Planner and PILOT."""
    rows = []
    for a in QUADROTOR_ARENAS:
        ours = [(label, load_summary(d, "quadrotor", a, root)) for d, label in NAVRL_RUNS]
        rows += _paper_rows("quadrotor", a, ours, ("NavRL", "EGO-Planner", "PILOT"),
                            interval=True, extra=_navrl_events)
    return _table((*HEAD_CI, "collided / timed out / left", "gated-off steps / trial",
                   "shield solves / trial", "shield failures / trial"), rows)


def _stall(s: dict | None) -> list[str]:
    if s is None:
        return ["-", "-"]
    return [_pct(s.get("under_speed_pct")), _pct(s.get("under_speed_cmd_pct"))]


def table_fixedwing_students(root: Path = ROOT) -> str:
    """Table VI: the fixed-wing MPC, PILOT and PILOT-S in the calibrated arenas (the shipped
    students, goal feature at 18 m, each with a second training seed; and the first ones, at
    1 m, with a second training seed of that PILOT), with the share of flight time below the
    8 m/s stall bound (flown, and asked for by the plan)."""
    return _ablation("fixedwing", FIXEDWING_ARENAS,
                     (("expert", "MPC (expert)"), ("pilot", "PILOT"),
                      ("pilot-g18-seed1", "PILOT, training seed 1"), ("pilot-s", "PILOT-S"),
                      ("pilot-s-g18-seed1", "PILOT-S, training seed 1"),
                      ("pilot-g1", "PILOT, goal at 1 m"),
                      ("pilot-paper-seed1", "PILOT, goal at 1 m, training seed 1"),
                      ("pilot-s-g1", "PILOT-S, goal at 1 m")),
                     ("MPC", "PILOT", "PILOT-S"), root,
                     ("flown < 8 m/s (%)", "planned < 8 m/s (%)"), _stall)


def sr_interval(summary: dict[str, Any]) -> str:
    """``SR [lo, hi]``: the success rate with its 95 % Wilson interval (%)."""
    lo, hi = wilson(summary["outcomes"]["success"], summary["trials"])
    return f"{summary['sr']:.0f} [{lo:.0f}, {hi:.0f}]"


#: the students of the generalization story: (results directory, label)
STORY = (("pilot-paper", "paper protocol"), ("pilot-paper-dagger", "paper + 3 DAgger rounds"),
         ("pilot-varied", "varied scenes"),
         ("pilot-varied-r2", "varied + 2 rounds (shipped before)"),
         ("pilot-dagger-r5", "varied + 5 rounds"),
         ("pilot-walldemos-seed2-r0", "varied + walls scenes"),
         (STUDENT, "varied + walls + 1 round (shipped)"))


def table_generalization(root: Path = ROOT) -> str:
    """SR [95 % Wilson interval] of the students of :data:`STORY` in the six quadrotor
    arenas, beside the paper's PILOT: what the scenes buy, and what DAgger buys."""
    return _beside_paper(STORY, root)


def _beside_paper(runs: Sequence[tuple[str, str]], root: Path) -> str:
    """SR [95 % Wilson interval] at the evaluation seeds of each (run directory, label),
    one row a quadrotor arena, beside the paper's PILOT."""
    rows = [[arena_label("quadrotor", a),
             *(sr_interval(load_summary(d, "quadrotor", a, root)) for d, _ in runs),
             f"{PAPER['quadrotor'][a]['PILOT'][0]:.0f}"] for a in QUADROTOR_ARENAS]
    return _table(("Evaluation arenas", *(label for _, label in runs), "paper PILOT"), rows)


def table_geofence(root: Path = ROOT) -> str:
    """The shipped generalist with and without ``geofence=true`` in the six quadrotor arenas:
    SR [95 % Wilson interval] and the failures by kind."""
    rows = []
    for a in QUADROTOR_ARENAS:
        cells = []
        for d in ("pilot", "pilot-geofence"):
            s = load_summary(d, "quadrotor", a, root)
            o = s["outcomes"]
            cells += [sr_interval(s), f"{o['collision']} / {o['timeout']} / {o['out_of_bounds']}"]
        rows.append([arena_label("quadrotor", a), *cells,
                     f"{PAPER['quadrotor'][a]['PILOT'][0]:.0f}"])
    return _table(("Evaluation arenas", "pilot (shipped)", "collision / timeout / out",
                   "geofence=true", "collision / timeout / out", "paper PILOT"), rows)


def table_mirror(root: Path = ROOT) -> str:
    """SR at the validation seeds (``results/validation-5000``) of ``pilot-varied-r2`` (then
    shipped) and of its two fine-tunes, with and without mirror images."""
    arenas = ("moderate", "dense", "tilted", "cube", "narrow_gap")
    runs = (("pilot", PREVIOUS), ("pilot-varied-mirror", "fine-tuned with mirror images"),
            ("pilot-varied-nomirror", "fine-tuned without them (control)"))
    return _validation_sr(runs, arenas, root)


def _validation_sr(runs: Sequence[tuple[str, str]], arenas: Sequence[str], root: Path,
                   platform: str = "quadrotor", seed: int = 5000) -> str:
    """A table of SR at the validation seeds (``results/validation-<seed>/<run>``): one row a
    (run directory, label), one column an arena of ``platform``."""
    rows = [[label, *(f"{load_summary(f'validation-{seed}/{d}', platform, a, root)['sr']:.0f}"
                      for a in arenas)] for d, label in runs]
    return _table((f"`--seed {seed}`", *(arena_label(platform, a) for a in arenas)), rows)


def table_walls_dagger(root: Path = ROOT) -> str:
    """The Narrow Gap at the validation seeds (``results/validation-5000``), SR and the
    failures by kind: ``pilot-varied-r2`` (then shipped); its DAgger rounds in ``varied-walls`` with
    privileged and with seen labels; the varied-scenes student made with the seen expert
    throughout; its recipe from scratch with mirror images; and that recipe re-run
    without them (its control, and round 0 at a second training seed); that recipe at training
    seeds 2 to 5 with both DAgger rounds and the weight average of each run's rounds; its
    round 0 with the encoder's column-band pooling and with the opening head; its round 0 on
    the varied and varied-walls demonstrations (training seeds 0, 1 and 2), the DAgger rounds
    of seeds 0 (rounds 1, 2 and 4), 1 and 2 and the weight average of each one's rounds 0-2."""
    runs = (("pilot", PREVIOUS),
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
            ("pilot-varied-seed1", "its recipe re-run, training seed 1 (round 0), AMD"),
            *(row for s in (2, 3, 4, 5) for row in (
                (f"pilot-varied-seed{s}",
                 f"its recipe re-run, training seed {s} (round 0), AMD"),
                (f"pilot-varied-seed{s}-r1", "+ DAgger in varied, round 1, AMD"),
                (f"pilot-varied-seed{s}-r2", "+ DAgger in varied, round 2, AMD"),
                (f"pilot-varied-seed{s}-soup", "+ the weight average of rounds 0-2, AMD"))),
            ("pilot-varied-columns-seed0",
             "its recipe with column-band pooling, training seed 0 (round 0), AMD"),
            ("pilot-varied-opening-seed0",
             "its recipe with the opening head, training seed 0 (round 0), AMD"),
            ("pilot-varied-walldemos-seed0",
             "varied + varied-walls demonstrations, training seed 0 (round 0), AMD"),
            ("pilot-varied-walldemos-seed0-r1", "+ DAgger in varied, round 1, AMD"),
            ("pilot-varied-walldemos-seed0-r2", "+ DAgger in varied, round 2, AMD"),
            ("pilot-varied-walldemos-seed0-soup", "+ the weight average of rounds 0-2, AMD"),
            ("pilot-varied-walldemos-seed0-r4", "+ DAgger in varied, round 4, AMD"),
            ("pilot-varied-walldemos-seed1",
             "varied + varied-walls demonstrations, training seed 1 (round 0), AMD"),
            ("pilot-varied-walldemos-seed1-r1", "+ DAgger in varied, round 1, AMD"),
            ("pilot-varied-walldemos-seed1-r2", "+ DAgger in varied, round 2, AMD"),
            ("pilot-varied-walldemos-seed1-soup", "+ the weight average of rounds 0-2, AMD"),
            ("pilot-varied-walldemos-seed2",
             "varied + varied-walls demonstrations, training seed 2 (round 0), AMD"),
            ("pilot-varied-walldemos-seed2-r1", "+ DAgger in varied, round 1, AMD"),
            ("pilot-varied-walldemos-seed2-r2", "+ DAgger in varied, round 2, AMD"),
            ("pilot-varied-walldemos-seed2-soup", "+ the weight average of rounds 0-2, AMD"))
    rows = []
    for d, label in runs:
        s = load_summary(f"validation-5000/{d}", "quadrotor", "narrow_gap", root)
        o = s["outcomes"]
        rows.append([label, f"{s['sr']:.0f}",
                     f"{o['collision']} / {o['timeout']} / {o['out_of_bounds']}"])
    return _table(("`--seed 5000`", "Narrow Gap SR (%)", "collision / timeout / out"), rows)


def table_soup(root: Path = ROOT) -> str:
    """SR at the validation seeds (``results/validation-5000``) in the six quadrotor arenas:
    ``pilot-varied-r2`` (then shipped), and round 2 and the soup of rounds 0-2 of its recipe's
    runs at training seeds 2 and 3."""
    runs = (("pilot", PREVIOUS),
            *(row for s in (2, 3) for row in (
                (f"pilot-varied-seed{s}-r2", f"training seed {s}, round 2"),
                (f"pilot-varied-seed{s}-soup", f"training seed {s}, soup of rounds 0-2"))))
    return _validation_sr(runs, QUADROTOR_ARENAS, root)


def table_walldemos(root: Path = ROOT) -> str:
    """SR at the validation seeds in the six quadrotor arenas: ``pilot-varied-r2`` (then
    shipped), and rounds 2 and 4 of the DAgger run from the round 0 trained on the varied and
    varied-walls demonstrations (``configs/dagger-varied-walldemos-seed0-cpu.yaml``, extended by
    ``configs/dagger-varied-walldemos-seed0-r4-cpu.yaml``)."""
    runs = (("pilot", PREVIOUS),
            ("pilot-varied-walldemos-seed0-r2", "wall demonstrations + 2 DAgger rounds"),
            ("pilot-varied-walldemos-seed0-r4", "wall demonstrations + 4 DAgger rounds"))
    return _validation_sr(runs, QUADROTOR_ARENAS, root)


def table_fresh_seeds(root: Path = ROOT) -> str:
    """SR at the fresh validation seeds (``results/validation-6000``) in the six quadrotor
    arenas: ``pilot-varied-r2`` (then shipped) and round 1 of the seed-2 wall-demonstration
    DAgger run (shipped since), flown for the latter's declared ship rule."""
    runs = (("pilot", PREVIOUS),
            ("pilot-varied-walldemos-seed2-r1",
             "wall demonstrations, seed 2, + 1 DAgger round (shipped since)"))
    return _validation_sr(runs, QUADROTOR_ARENAS, root, seed=6000)


def _symmetric_runs(label: str) -> tuple[tuple[str, str], ...]:
    return (("pilot", label), ("pilot-symmetric", "the same, `symmetric=true`"))


def table_symmetric(root: Path = ROOT) -> str:
    """SR at the validation seeds of ``pilot-varied-r2`` (then shipped) with and without
    ``symmetric=true`` (the mean of the network and its mirror image), six arenas."""
    return _validation_sr(_symmetric_runs(PREVIOUS), QUADROTOR_ARENAS, root)


def table_symmetric_fixedwing(root: Path = ROOT) -> str:
    """The same for the shipped fixed-wing PILOT in its three arenas."""
    return _validation_sr(_symmetric_runs("shipped `pilot`"), FIXEDWING_ARENAS, root,
                          "fixedwing")


def table_fixedwing_dagger(root: Path = ROOT) -> str:
    """SR [95 % Wilson interval] of the fixed-wing PILOT and PILOT-S in the three calibrated
    arenas: the first shipped models (goal feature saturated at 1 m), after each DAgger round
    from them, fine-tuned from them on the late approaches of ``train-approach``, the
    shipped models (the goal feature saturated at 18 m) and PILOT's second DAgger round from
    the shipped one."""
    stages = [("-g1", "1 m, shipped before"), ("-fwdagger-r1", "1 m + DAgger 1"),
              ("-fwdagger-r2", "1 m + DAgger 2"), ("-fwdagger-r3", "1 m + DAgger 3"),
              ("-approach", "1 m + approaches"), ("", "18 m, shipped")]
    runs = [(v + suffix, f"{'PILOT' if v == 'pilot' else 'PILOT-S'}, {label}")
            for v in ("pilot", "pilot-s") for suffix, label in stages]
    runs.insert(len(stages), ("pilot-g18-fwdagger-r2", "PILOT, 18 m + DAgger 2"))
    rows = [[label, *(sr_interval(load_summary(d, "fixedwing", a, root))
                      for a in FIXEDWING_ARENAS)] for d, label in runs]
    rows.append(["paper PILOT", *(f"{PAPER['fixedwing'][a]['PILOT'][0]:.0f}"
                                  for a in FIXEDWING_ARENAS)])
    return _table(("SR (%) [95 % CI]", *(arena_label("fixedwing", a)
                                         for a in FIXEDWING_ARENAS)), rows)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


#: the runs of the limits table: (results directory, label)
LIMITS = (("expert", "expert"), ("pilot-paper-nolimits", "paper protocol, limits=false"),
          ("pilot-paper", "paper protocol (limits projected)"),
          ("pilot", "pilot (shipped, limits projected)"))


def table_limits(root: Path = ROOT) -> str:
    """Dense: the share of flight time above the speed and acceleration limits (flown,
    mean over all 100 trials), with SR and CT."""
    rows = []
    for d, label in LIMITS:
        s = load_summary(d, "quadrotor", "dense", root)
        rows.append([label, sr_interval(s), _f3(s["ct_ms"]), _pct(s.get("over_speed_pct")),
                     _pct(s.get("over_accel_pct"))])
    return _table(("Dense, 100 trials", "SR (%) [95 % CI]", "CT (ms)",
                   "time over 3 m/s (%)", "time over 4 m/s² (%)"), rows)


def table_dagger_rounds(root: Path = ROOT) -> str:
    """Each DAgger round of the committed runs (``results/dagger/<run>.jsonl``, copies of
    the runs' ``rounds.jsonl``): the quadrotor's (``-seen``: labelled by the seen expert;
    ``varied-seen`` from its demonstrations too, the AMD VM's run; ``varied-mirror``: the
    generalist from scratch with mirror images, ``varied-control``: ``pilot-varied-r2``'s recipe
    re-run beside it, both on the AMD VM; ``varied-seed2`` … ``varied-seed5``: that recipe
    at training seeds 2 to 5, two side by side there; ``varied-walldemos-seed0``: from the
    round 0 trained on the varied and varied-walls demonstrations, aggregating both, 4 rounds;
    ``varied-walldemos-seed1``, its training seed 1, whose round 2 was resumed after its
    flight, so its fly time is not in the log, and ``varied-walldemos-seed2``), the
    fixed-wing PILOT's (from the 1 m and the 18 m model) and PILOT-S's."""
    rows = []
    for run in ("paper", "varied", "varied-walls", "varied-walls-seen", "varied-seen",
                "varied-mirror", "varied-control", "varied-seed2", "varied-seed3",
                "varied-seed4", "varied-seed5", "varied-walldemos-seed0", "varied-walldemos-seed1",
                "varied-walldemos-seed2", "fixedwing-pilot",
                "fixedwing-pilot-s",
                "fixedwing-pilot-g18"):
        path = Path(root) / "results" / "dagger" / f"{run}.jsonl"
        for line in path.read_text().splitlines():
            r = json.loads(line)
            held = "-" if r["sr_held_out"] is None else f"{r['sr_held_out']:.0f}"
            rows.append([run, str(r["round"]), f"{r['beta']:.3g}", str(r["episodes"]),
                         f"{r['sr_flown']:.0f}", held, str(r["steps_total"]),
                         f"{r['fly_s']:.0f}", f"{r['train_s']:.0f}",
                         sig(r["val_imitation"])])
    return _table(("run", "round", "β", "episodes", "SR flown (%)", "SR held out (%)",
                   "DAgger steps", "fly (s)", "train (s)", "val imitation"), rows)


def table_pipeline(root: Path = ROOT) -> str:
    """The wall time of each stage that made the shipped generalist
    (``benchmarks/results/bench_generalist.json``)."""
    d = load_benchmark("bench_generalist", root)
    rows = [[stage["stage"], stage["command"], f"{stage['wall_s'] / 60:.1f}"]
            for stage in d["stages"]]
    rows.append(["total", "", f"{sum(s['wall_s'] for s in d['stages']) / 60:.1f}"])
    return _table(("stage", "command", "wall (min)"), rows)


def table_runs(root: Path = ROOT) -> str:
    """Each committed run: its outcomes and wall time (``results/machine.json``)."""
    machine = load_machine(root)
    rows = []
    for path in committed_runs(root):
        key = f"{path.parent.name}/{path.name}"
        s = json.loads((path / "summary.json").read_text())
        o = s["outcomes"]
        wall = machine["runs"].get(key, {}).get("wall_s")
        rows.append([f"`results/{key}`", str(s["trials"]), str(o["success"]),
                     str(o["collision"]), str(o["timeout"]), str(o["out_of_bounds"]),
                     "-" if wall is None else f"{wall:.0f}"])
    return _table(("run", "trials", "success", "collision", "timeout", "out of bounds",
                   "wall (s)"), rows)


def table_calibration_fixedwing(root: Path = ROOT) -> str:
    """The fixed-wing expert in the candidate arenas of the calibration
    (``benchmarks/results/calibrate_fixedwing.json``)."""
    rows = [[r["density_per_m2"], f"U[{r['radius_m'][0]:g}, {r['radius_m'][1]:g}]",
             f"{r['sr_pct']:.0f}", f"{r['tl_m']:.1f}", f"{r['tl_excess_m']:.1f}",
             f"{r['d2no_m']:.2f}"]
            for r in load_benchmark("calibrate_fixedwing", root)["candidates"]]
    return _table(("density (per m²)", "radii (m)", "SR (%)", "TL (m)",
                   "TL over the straight line (m)", "D2NO (m)"), rows)


def table_bench_depth(root: Path = ROOT) -> str:
    d = load_benchmark("bench_depth", root)
    rows = [[r["resolution"], f"{r['pilot_render_ms']:.3f} ms",
             f"{r['pilot_render_with_noise_ms']:.3f} ms", f"{r['embree_ms']:.2f} ms",
             f"{r['pilot_rays_per_s'] / 1e6:.1f} M", f"{r['embree_rays_per_s'] / 1e6:.1f} M",
             f"{r['speedup_vs_embree']:.1f}×",
             f"{r['embree_mesh_max_abs_depth_error_m'] * 1e3:.1f} mm"] for r in d["depth"]]
    return _table(("resolution", "PILOT render", "with noise", "Embree", "PILOT rays/s",
                   "Embree rays/s", "speed-up", "Embree mesh error"), rows)


def table_bench_episode(root: Path = ROOT) -> str:
    rows = []
    for c in load_benchmark("bench_episode", root)["cases"]:
        label = (f"{c['platform']}, {c['mode'].replace('_', ' ')}" if c["mode"]
                 else c["platform"])
        rows.append([f"{label} ({c['physics_steps_per_plan']:.0f} physics steps)",
                     f"{c['loop_overhead_ms_per_plan']:.2f}", f"{c['render_ms_per_plan']:.2f}",
                     f"{c['vehicle_physics_ms_per_plan']:.2f}", f"{c['sdf_ms_per_plan']:.2f}",
                     f"{c['other_ms_per_plan']:.2f}", f"{c['simulated_s_per_wall_s']:.0f}"])
    return _table(("platform / vehicle", "loop ms per plan", "depth render", "vehicle physics",
                   "SDF checks", "other", "simulated s per wall s"), rows)


def table_bench_expert(root: Path = ROOT) -> str:
    cases = load_benchmark("bench_expert", root)["cases"]
    base = next(c["step_ms_median"] for c in cases if c["obstacle_points"] == "nearest")
    rows = [[f"`{c['obstacle_points']}`", f"{c['platform']} {c['arena']}", str(c["plans"]),
             sig(c["step_ms_median"]), sig(c["step_ms_p95"]),
             f"{c['step_ms_median'] / base:.1f}", f"{c['osqp_iterations_median']:.0f}",
             f"{c['osqp_iterations_p95']:.0f}", f"{c['obstacle_slots_per_step_median']:.0f}",
             str(c["fallbacks"])] for c in cases]
    return _table(("obstacle_points", "arena", "plans", "step median (ms)", "step p95 (ms)",
                   "× nearest", "OSQP iterations median", "p95", "obstacle rows median",
                   "fallbacks"), rows)


def table_bench_collect(root: Path = ROOT) -> str:
    d = load_benchmark("bench_collect", root)
    runs = d["runs"]
    base = runs["workers_1"]["steps_per_s"]
    rows = []
    for key, r in runs.items():
        rows.append([key.split("_")[-1], str(r["episodes"]), f"{r['wall_s']:.1f}",
                     f"{r['episodes_per_min']:.0f}", f"{r['steps_per_s']:.0f}",
                     f"{r['steps_per_s'] / base:.2f}",
                     f"{r['share_expert'] * 100:.0f} %", f"{r['share_render'] * 100:.0f} %",
                     f"{r['share_physics'] * 100:.0f} %", f"{r['bytes_per_step'] / 1e3:.1f}"])
    return _table(("workers", "episodes", "wall (s)", "episodes/min", "steps/s", "× 1 worker",
                   "expert", "depth render", "physics, SDF, log", "kB per step"), rows)


def table_bench_train(root: Path = ROOT) -> str:
    rows = [[r["preset"], "bf16 autocast" if r["bf16"] else "float32",
             f"{r['parameters'] / 1e6:.2f} M", f"{r['median_step_s']:.3f}",
             f"{r['samples_per_s']:.1f}"] for r in load_benchmark("bench_train", root)["runs"]]
    return _table(("preset", "precision", "parameters", "median step (s)", "samples/s"), rows)


def table_bench_latency(root: Path = ROOT) -> str:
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
    return _table(("planner", f"CPU preset (width {cpu['encoder_width']})",
                   f"paper preset (width {paper['encoder_width']})"), rows)


def table_bench_baselines(root: Path = ROOT) -> str:
    """The honest compute comparison (benchmarks/bench_baselines.py): each planner's step on
    one ego flight, and the ego and navrl steps' parts."""
    b = load_benchmark("bench_baselines", root)
    names = {"student_streaming_onnx": "student, streaming (onnxruntime)",
             "ego": "EGO-style (map update included)",
             "navrl": "NavRL-style (map update and rays included)",
             "expert_nearest": "expert, nearest",
             "expert_all": "expert, all (paper)"}
    rows = [[label, sig(b["planners"][k]["median_ms"]), sig(b["planners"][k]["p95_ms"]),
             sig(b["planners"][k]["median_ms"] / b["planners"]["student_streaming_onnx"][
                 "median_ms"])] for k, label in names.items()]
    rows += [[f"{planner}: {part}", sig(v["median_ms"]), sig(v["p95_ms"]), "-"]
             for planner in ("ego", "navrl") for part, v in b[f"{planner}_breakdown"].items()]
    return _table(("step", "median (ms)", "p95 (ms)", "× student"), rows)


def table_bench_ros2(root: Path = ROOT) -> str:
    """What the ROS 2 node adds to the student's step (benchmarks/bench_ros2.py)."""
    d = load_benchmark("bench_ros2", root)
    rows = [[f"`limits={'true' if key == 'limits_on' else 'false'}`", str(r["frames"]),
             sig(r["latency_ms_median"]), sig(r["latency_ms_p95"]),
             sig(d["runtime_step_ms_median"]), f"**{sig(r['added_to_runtime_step_ms_median'])}**"]
            for key, r in d["runs"].items()]
    rows += [[f"decoding one {name} image (before arrival)", "-", sig(ms), "-", "-", "-"]
             for name, ms in d["image_decode_ms_median"].items()]
    return _table(("node setting", "frames", "arrival → published, median (ms)", "p95 (ms)",
                   "`Runtime.step` alone, median (ms)", "added (ms)"), rows)


def table_ros2_topics(root: Path = ROOT) -> str:
    """The node's topics (:data:`pilot.ros2.node.TOPIC_SPECS`, the defaults of
    :data:`pilot.ros2.node.TOPICS`)."""
    from pilot.ros2.node import TOPIC_SPECS, TOPICS

    rows = [[("in: " if role in ("depth", "odometry", "goal") else "out: ") +
             role.replace("_", " "), f"`{TOPICS[role]}`", *TOPIC_SPECS[role]]
            for role in TOPICS]
    return _table(("role", "topic (default)", "type", "QoS", "frame"), rows)


def table_bench_startup(root: Path = ROOT) -> str:
    d = load_benchmark("bench_startup", root)
    rows = [[f"`{statement}`", f"{r['s_median']:.2f}", str(r["pilot_modules"]),
             "yes" if r["torch"] else "no"] for statement, r in d["cold_start"].items()]
    return _table((f"statement (fresh interpreter, median of {d['repeats']})", "wall (s)",
                   "pilot modules loaded", "torch loaded"), rows)


def table_bench_startup_step(root: Path = ROOT) -> str:
    step = load_benchmark("bench_startup", root)["student_step"]
    base = step["plan_us_median"]["onnx"]
    rows = [[f"`{backend}`", f"{us:.0f}", f"{us / base:.2f}"]
            for backend, us in step["plan_us_median"].items()]
    return _table((f"backend ({step['steps']} recorded steps)", "`plan` median (µs)",
                   "× onnx"), rows)


def table_arenas(root: Path = ROOT) -> str:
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
            if spec.draw == "varied":
                lo, hi = A.VARIED["density"]
                rows.append([platform, f"`{name}`", what(spec, lay), density(lo, hi) +
                             " (½ with walls)", "-"])
                continue
            lo, hi = (round(d * lay.region_area) for d in spec.density)
            count = "-" if drawn else (str(lo) if lo == hi else f"{lo}–{hi}")
            rows.append([platform, f"`{name}`", what(spec, lay),
                         "-" if drawn else density(*spec.density), count])
    return _table(("platform", "name", "obstacles", "density (per m²)", "count"), rows)


def table_zarr_arrays(root: Path = ROOT) -> str:
    """The per-step arrays of a demonstration store, from :mod:`pilot.data.schema`."""
    from pilot.data.schema import STEP_ARRAYS

    return _table(("`data/<name>`", "dtype", "shape and meaning"),
                  [[f"`{k}`", dtype, text.replace("|", "\\|")]
                   for k, (dtype, text) in STEP_ARRAYS.items()])


PAPER_PARTS = ("table1", "table2", "table3", "table4", "table5", "table6")


def _paper_part(name: str) -> Callable[[Path], str]:
    """One table of the committed ``pilot paper`` run (``results/paper``), with the paper's
    claims checked under it (:mod:`pilot.eval.paper_report`)."""
    def table(root: Path = ROOT) -> str:
        from pilot.eval.paper_report import claims_markdown, load_run, tables

        run = load_run(Path(root) / "results" / "paper")
        claims = claims_markdown(run, name)
        return tables(run, [name])[name][0] + (
            f"\nThe paper's claims, arena by arena:\n\n{claims}" if claims else "")
    table.__doc__ = f"``results/paper/tables/{name}.md`` and its claims."
    return table


TABLES: dict[str, Callable[[Path], str]] = {
    **{f"paper_{name}": _paper_part(name) for name in PAPER_PARTS},
    "headline": table_headline,
    "expert": table_expert,
    "student": table_student,
    "quadrotor_paper": table_quadrotor_paper,
    "ablation_s": table_ablation_s,
    "ablation_history": table_ablation_history,
    "ablation_acceleration": table_ablation_acceleration,
    "fixedwing_students": table_fixedwing_students,
    "ego": table_ego,
    "navrl": table_navrl,
    "straight": table_straight,
    "generalization": table_generalization,
    "fixedwing_dagger": table_fixedwing_dagger,
    "geofence": table_geofence,
    "mirror": table_mirror,
    "soup": table_soup,
    "symmetric": table_symmetric,
    "walldemos": table_walldemos,
    "fresh_seeds": table_fresh_seeds,
    "symmetric_fixedwing": table_symmetric_fixedwing,
    "walls_dagger": table_walls_dagger,
    "limits": table_limits,
    "dagger_rounds": table_dagger_rounds,
    "pipeline": table_pipeline,
    "runs": table_runs,
    "calibration_fixedwing": table_calibration_fixedwing,
    "bench_depth": table_bench_depth,
    "bench_episode": table_bench_episode,
    "bench_expert": table_bench_expert,
    "bench_collect": table_bench_collect,
    "bench_train": table_bench_train,
    "bench_latency": table_bench_latency,
    "bench_startup": table_bench_startup,
    "bench_ros2": table_bench_ros2,
    "ros2_topics": table_ros2_topics,
    "bench_baselines": table_bench_baselines,
    "bench_startup_step": table_bench_startup_step,
    "arenas": table_arenas,
    "zarr_arrays": table_zarr_arrays,
}


# -- the docs ---------------------------------------------------------------------------------

def doc_files(root: Path = ROOT) -> list[Path]:
    """README.md and every docs/*.md."""
    root = Path(root)
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def render(name: str, root: Path = ROOT) -> str:
    """The body of block ``name``: the table with a blank line either side."""
    if name not in TABLES:
        raise KeyError(f"no table named {name!r} (known: {', '.join(TABLES)})")
    return "\n" + TABLES[name](Path(root)) + "\n"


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
    parser = argparse.ArgumentParser(prog="python -m pilot.eval.tables",
                                     description="render the docs' tables from results/ and "
                                                 "benchmarks/results/")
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
