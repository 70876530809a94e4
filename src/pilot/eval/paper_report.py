"""The tables, claims, figures and report of a ``pilot paper`` run, from its kept files.

Every number here is read from ``paper.json``, ``cells.json`` and each cell's
``summary.json`` and ``figure.json`` (:mod:`pilot.eval.paper` lists them), never from the
per-step arrays, so ``pilot paper --from results/paper`` writes the same table bytes on
every run. A cell not flown reads "not run".

SR is shown with its 95 % Wilson interval; D2NO, TL and CT are means over successful
trials, as the paper defines them. Each table says, cell by cell, whether the paper's SR
lies inside our interval. A claim of the paper's text (:data:`CLAIMS`) is checked per arena
on SR by the two intervals: ``holds`` (ours in the claimed order, intervals apart),
``within noise`` (in the claimed order, intervals overlap), ``not reproduced`` (the other
order, intervals overlap) or ``contradicted`` (the other order, intervals apart); a claim on
a mean (D2NO, TL, CT, TCS) has no interval and is ``holds`` or ``not reproduced``.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pilot.errors import ConfigError
from pilot.eval.metrics import wilson
from pilot.eval.paper import PARTS, cell_dir
from pilot.eval.paper_numbers import PAPER
from pilot.eval.records import (
    check_cell_walls,
    check_figure,
    check_paper_record,
    check_summary,
)
from pilot.eval.report import arena_label

Cell = tuple[str, str, str]  # (row, platform, arena)


@dataclass
class Run:
    """A run's kept files, read once."""

    record: dict[str, Any]
    walls: dict[str, Any]
    summaries: dict[Cell, dict[str, Any]]
    root: Path

    def label(self, row: str) -> str:
        return self.record["rows"].get(row, {}).get("label", row)

    def paper_name(self, row: str) -> str | None:
        return self.record["rows"].get(row, {}).get("paper")

    figures: dict[Cell, dict[str, Any]]

    def figure(self, cell: Cell) -> dict[str, Any] | None:
        return self.figures.get(cell)


def load_run(root: str | Path) -> Run:
    """A run's kept files, each checked against its schema (:mod:`pilot.eval.records`)
    before anything is drawn: ``paper.json``, ``cells.json``, every cell's ``summary.json``
    (its folder must name a row of the run, and a platform and arena its summary agrees
    with) and ``figure.json``."""
    from pilot.world import PLATFORMS
    from pilot.world.arenas import arena_names

    root = Path(root)
    path = root / "paper.json"
    if not path.exists():
        raise ConfigError(f"{root}: no paper.json (not a pilot paper run)")
    record = check_paper_record(_read_json(path), path)
    walls_path = root / "cells.json"
    walls = check_cell_walls(_read_json(walls_path), walls_path) if walls_path.exists() \
        else {}
    summaries = {}
    for s in sorted((root / "cells").glob("*/*/summary.json")):
        row, folder = s.parent.parent.name, s.parent.name
        platform, _, arena = folder.partition("_")
        if row not in record["rows"]:
            raise ConfigError(f"{s}: row {row!r} is not one of the run's "
                              f"({', '.join(record['rows'])})")
        if platform not in PLATFORMS or not arena:
            raise ConfigError(f"{s.parent}: a cell folder is PLATFORM_ARENA with PLATFORM one "
                              f"of {', '.join(PLATFORMS)}, got {folder!r}")
        if arena not in arena_names(platform):
            raise ConfigError(f"{s.parent}: no {platform} arena {arena!r}")
        summary = summaries[(row, platform, arena)] = check_summary(
            _read_json(s), s, trials=record["trials"], cell=(platform, arena))
        flown = record["rows"][row]["planners"].get(platform)
        if summary["planner"] != flown or summary["seed"] != record["seed"]:
            raise ConfigError(f"{s}: planner {summary['planner']!r} from seed "
                              f"{summary['seed']}; the run's row {row} flies {flown!r} from "
                              f"seed {record['seed']}")
    unknown = sorted({key.split("/")[0] for key in walls} - set(record["rows"]))
    if unknown:
        raise ConfigError(f"{walls_path}: rows {unknown} are not the run's")
    figures = {cell: check_figure(_read_json(path), path) for cell in summaries
               if (path := cell_dir(root, cell) / "figure.json").exists()}
    return Run(record, walls, summaries, root, figures)


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise ConfigError(f"{path}: not a readable JSON file ({err})") from None


# -- formatting ----------------------------------------------------------------------------

def _f3(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def _sig(x: float | None) -> str:
    return "-" if x is None else f"{x:.4g}"


def interval(s: dict[str, Any]) -> tuple[float, float]:
    return wilson(s["outcomes"]["success"], s["trials"])


def sr_text(s: dict[str, Any]) -> str:
    lo, hi = interval(s)
    return f"{s['sr']:.0f} [{lo:.0f}, {hi:.0f}]"


def _markdown(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows]) + "\n"


def _csv(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(head)
    writer.writerows(["" if v is None else v for v in r] for r in rows)
    return buffer.getvalue()


# -- Tables III–VI -------------------------------------------------------------------------

def _paper_values(run: Run, cell: Cell) -> tuple[float | None, ...]:
    row, platform, arena = cell
    name = run.paper_name(row)
    return PAPER.get(platform, {}).get(arena, {}).get(name, (None,) * 4) if name else \
        (None,) * 4


def paper_vs_interval(paper_sr: float | None, s: dict[str, Any]) -> str:
    """Where the paper's SR lies against our 95 % interval."""
    if paper_sr is None:
        return "-"
    lo, hi = interval(s)
    return "inside" if lo <= paper_sr <= hi else ("paper above" if paper_sr > hi
                                                  else "paper below")


def _extra_columns(part: str) -> tuple[tuple[str, ...], Callable[[dict], list[str]]]:
    if part == "table5":
        return (("THS μ", "THS σ²", "TCS μ", "TCS σ²"),
                lambda s: [_sig(s["ths_mean"]), _sig(s["ths_var"]), _sig(s["tcs_mean"]),
                           _sig(s["tcs_var"])])
    if part == "table6":
        return (("flown < 8 m/s (%)",),
                lambda s: ["-" if s.get("under_speed_pct") is None
                           else f"{s['under_speed_pct']:.2f}"])
    return (), lambda s: []


HEAD = ("Evaluation arenas", "Algorithms", "SR (%) [95 % CI]", "paper SR", "paper SR vs CI",
        "D2NO (m)", "paper", "TL (m)", "paper", "CT (ms)", "paper")
CSV_HEAD = ("platform", "arena", "row", "algorithm", "trials", "successes", "sr", "sr_lo",
            "sr_hi", "d2no_m", "tl_m", "ct_ms", "ths_mean", "ths_var", "tcs_mean", "tcs_var",
            "under_speed_pct", "paper_algorithm", "paper_sr", "paper_d2no_m", "paper_tl_m",
            "paper_ct_ms", "paper_sr_vs_ci")


def result_table(run: Run, part: str, cells: Sequence[Cell]) -> tuple[str, str]:
    """One of Tables III–VI: (Markdown, CSV)."""
    extra_head, extra = _extra_columns(part)
    rows, csv_rows, previous = [], [], None
    for cell in cells:
        row, platform, arena = cell
        label = arena_label(platform, arena)
        first = label if label != previous else ""
        previous = label
        p_sr, p_d2no, p_tl, p_ct = _paper_values(run, cell)
        s = run.summaries.get(cell)
        if s is None:
            rows.append([first, run.label(row), "not run",
                         "-" if p_sr is None else f"{p_sr:.0f}", "-", "-", _f3(p_d2no), "-",
                         _f3(p_tl), "-", _f3(p_ct), *["-"] * len(extra_head)])
            continue
        lo, hi = interval(s)
        versus = paper_vs_interval(p_sr, s)
        rows.append([first, run.label(row), sr_text(s), "-" if p_sr is None else f"{p_sr:.0f}",
                     versus, _f3(s["d2no"]), _f3(p_d2no), _f3(s["tl"]), _f3(p_tl),
                     _f3(s["ct_ms"]), _f3(p_ct), *extra(s)])
        csv_rows.append([platform, arena, row, run.label(row), s["trials"],
                         s["outcomes"]["success"], s["sr"], round(lo, 2), round(hi, 2),
                         s["d2no"], s["tl"], s["ct_ms"], s["ths_mean"], s["ths_var"],
                         s["tcs_mean"], s["tcs_var"], s.get("under_speed_pct"),
                         run.paper_name(row), p_sr, p_d2no, p_tl, p_ct, versus])
    return _markdown((*HEAD, *extra_head), rows), _csv(CSV_HEAD, csv_rows)


# -- Tables I–II ---------------------------------------------------------------------------

def table_training(run: Run) -> tuple[str, str]:
    """Table I: the paper's policy training beside the shipped paper-protocol students'."""
    students = run.record["configs"]["students"]

    def ours(platform: str) -> list[str]:
        st = students[platform]
        c, t = st["config"], st.get("training_config") or {}
        lr = t.get("learning_rate")
        return [f"ResNet-18 layout, base width {c['encoder_width']}, output stride "
                f"{c['encoder_output_stride']}", "ReLU", "Adam",
                "{1,2,4}" if c["temporal"] == "tcn" else "none (no TCN)",
                "-" if lr is None else f"{lr:g} ({t.get('lr_schedule', 'constant')})",
                str(c["mlp_hidden"]), str(t.get("epochs", st["training"].get("epochs", "-"))),
                str(t.get("batch_size", "-")), "3" if c["temporal"] == "tcn" else "0", "2",
                str(c["history"])]

    names = ("Type of ResNet", "MLP activation function", "Optimizer", "TCN dilation factor",
             "Learning rate η", "MLP hidden units", "Training epochs", "Batch size",
             "Number of TCN layers", "Number of MLP layers", "History length k")
    paper = ("ResNet18", "ReLU", "Adam", "{1,2,4}", "0.0001", "256", "200", "64", "3", "2",
             "10")
    q, f = ours("quadrotor"), ours("fixedwing")
    rows = [[n, p, a, b] for n, p, a, b in zip(names, paper, q, f, strict=True)]
    head = ("Parameter", "paper", f"ours: quadrotor ({students['quadrotor']['model']})",
            f"ours: fixed-wing ({students['fixedwing']['model']})")
    return _markdown(head, rows), _csv(head, rows)


def table_expert(run: Run) -> tuple[str, str]:
    """Table II: the expert's weights and the vehicles' bounds, the paper's and ours."""
    e = run.record["configs"]["experts"]
    keys = (("λ_g", "weight_goal", (8, 8)), ("λ_u", "weight_input", (0.4, 0.4)),
            ("λ_s,1", "weight_slack_linear", (70, 100)),
            ("λ_s,2", "weight_slack_quadratic", (50, 70)),
            ("d_s (m)", "safety_distance_m", (0.75, 2.0)),
            ("‖v̄‖ (m/s)", "max_speed", (3, 12)), ("‖v̲‖ (m/s)", "min_speed", (0, 8)),
            ("‖ū‖ (m/s²)", "max_acceleration", (4, 16)))
    rows = [[name, f"{p[0]:g}", f"{e['quadrotor'][k]:g}", f"{p[1]:g}",
             f"{e['fixedwing'][k]:g}"] for name, k, p in keys]
    rows.append(["‖u̲‖ (m/s²)", "0", "0", "0", "0"])
    head = ("Parameter", "paper quadrotor", "ours quadrotor", "paper fixed-wing",
            "ours fixed-wing")
    return _markdown(head, rows), _csv(head, rows)


# -- the claims ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Claim:
    """``row_a`` beats ``row_b`` on ``metric`` (``sr``: higher, with intervals; ``d2no``:
    higher; ``tl``, ``ct_ms``, ``tcs_mean``: lower) in each of ``arenas``."""

    part: str
    text: str
    row_a: str
    row_b: str
    metric: str
    platform: str
    arenas: tuple[str, ...]


QUAD6 = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap")
CLAIMS = (
    Claim("table3", "PILOT's SR is higher than PILOT-S's in the complex arenas", "pilot-paper",
          "pilot-s", "sr", "quadrotor", ("dense", "tilted", "cube", "narrow_gap")),
    Claim("table3", "PILOT keeps a larger D2NO than PILOT-S", "pilot-paper", "pilot-s",
          "d2no", "quadrotor", QUAD6),
    Claim("table3", "PILOT flies a shorter TL than PILOT-S", "pilot-paper", "pilot-s", "tl",
          "quadrotor", QUAD6),
    Claim("table3", "PILOT computes faster than the MPC expert (paper: ~8.7 vs ~54 ms)",
          "pilot-paper", "mpc-all", "ct_ms", "quadrotor", QUAD6),
    Claim("table3", "PILOT's SR is higher than EGO-Planner's", "pilot-paper", "ego", "sr",
          "quadrotor", ("moderate", "dense", "tilted", "cube")),
    Claim("table3", "EGO-Planner's SR is higher than PILOT's in the Narrow Gap", "ego",
          "pilot-paper", "sr", "quadrotor", ("narrow_gap",)),
    Claim("table3", "PILOT keeps a larger D2NO than EGO-Planner", "pilot-paper", "ego",
          "d2no", "quadrotor", QUAD6),
    Claim("table3", "PILOT's SR is higher than NavRL's", "pilot-paper", "navrl", "sr",
          "quadrotor", ("sparse", "moderate", "dense", "narrow_gap")),
    Claim("table3", "PILOT keeps a larger D2NO than NavRL", "pilot-paper", "navrl", "d2no",
          "quadrotor", QUAD6),
    Claim("table4", "k = 10 beats k = 5 on SR in Dense", "pilot-paper", "pilot-h5", "sr",
          "quadrotor", ("dense",)),
    Claim("table4", "k = 10 beats k = 15 on SR in Dense", "pilot-paper", "pilot-h15", "sr",
          "quadrotor", ("dense",)),
    Claim("table5", "PILOT's SR is higher than PILOT-A's", "pilot-paper", "pilot-a", "sr",
          "quadrotor", ("moderate", "dense")),
    Claim("table5", "PILOT's control changes (TCS μ) are smaller than PILOT-A's",
          "pilot-paper", "pilot-a", "tcs_mean", "quadrotor", ("sparse", "moderate", "dense")),
    Claim("table6", "PILOT's SR is higher than PILOT-S's (fixed-wing)", "pilot-paper",
          "pilot-s", "sr", "fixedwing", ("moderate", "dense")),
    Claim("table6", "PILOT flies closer to obstacles than the MPC (smaller D2NO)", "mpc",
          "pilot-paper", "d2no", "fixedwing", ("sparse", "moderate")),
)
HIGHER = {"sr", "d2no"}


def verdict(claim: Claim, a: dict[str, Any], b: dict[str, Any]) -> str:
    """One arena's verdict on a claim (see the module docstring), with the numbers."""
    m = claim.metric
    if m == "sr":
        (alo, ahi), (blo, bhi) = interval(a), interval(b)
        numbers = f"{sr_text(a)} vs {sr_text(b)}"
        ordered = a["sr"] > b["sr"]
        apart = alo > bhi or blo > ahi
        word = ("holds" if apart else "within noise") if ordered else \
            ("contradicted" if apart else "not reproduced")
        return f"{word}: {numbers}"
    va, vb = a.get(m), b.get(m)
    if va is None or vb is None:
        return "no successful trial to compare"
    ordered = va > vb if m in HIGHER else va < vb
    return f"{'holds' if ordered else 'not reproduced'}: {va:.3f} vs {vb:.3f}"


def claims_markdown(run: Run, part: str) -> str:
    lines = []
    for claim in (c for c in CLAIMS if c.part == part):
        lines.append(f"- {claim.text} ({run.label(claim.row_a)} vs {run.label(claim.row_b)}, "
                     f"{claim.metric}):")
        for arena in claim.arenas:
            a = run.summaries.get((claim.row_a, claim.platform, arena))
            b = run.summaries.get((claim.row_b, claim.platform, arena))
            text = "not run" if a is None or b is None else verdict(claim, a, b)
            lines.append(f"  - {arena_label(claim.platform, arena)}: {text}")
    return "\n".join(lines) + ("\n" if lines else "")


# -- figures --------------------------------------------------------------------------------

STYLE = {"pilot-paper": ("tab:red", "-"), "pilot-s": ("tab:blue", ":"),
         "mpc": ("tab:orange", "-."), "mpc-all": ("tab:brown", "-."),
         "pilot-a": ("tab:green", "--")}


def _series(run: Run, cells: Sequence[Cell]) -> list[tuple[Cell, dict[str, Any]]]:
    return [(c, d) for c in cells if (d := run.figure(c)) is not None]


def _legend(run: Run, cell: Cell, d: dict[str, Any]) -> str:
    return f"{run.label(cell[0])} ({d['outcome']})"


def fig_mc_trajectory(run: Run, cells: Sequence[Cell], path: Path) -> Path | None:
    """Top views, two arenas a row, each with trial 0's path of every row (the outcomes in
    the title); one legend."""
    from pilot.viz import plot_top_view, plt
    from pilot.world import make_arena

    series = _series(run, cells)
    if not series:
        return None
    arenas = list(dict.fromkeys(c[2] for c, _ in series))
    rows = (len(arenas) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(12, 3.6 * rows), dpi=110, squeeze=False)
    for ax, arena in zip(axes.flat, arenas, strict=False):
        here = [(c, d) for c, d in series if c[2] == arena]
        plot_top_view(make_arena("quadrotor", arena, here[0][1]["seed"]), None, ax=ax)
        for cell, d in here:
            colour, ls = STYLE.get(cell[0], ("0.3", "-"))
            p = np.asarray(d["position"])
            ax.plot(p[:, 0], p[:, 1], ls, color=colour, lw=1.4, label=run.label(cell[0]))
        if ax.get_legend() is not None:
            ax.get_legend().remove()  # one legend for the figure, below
        outcomes = ", ".join(f"{run.label(c[0])} {d['outcome']}" for c, d in here)
        ax.set_title(f"{arena_label('quadrotor', arena)}, seed {here[0][1]['seed']}: "
                     f"{outcomes}", fontsize=8)
    for ax in axes.flat[len(arenas):]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path)
    plt.close(fig)
    return path


def fig_profiles(run: Run, cells: Sequence[Cell], path: Path) -> Path | None:
    """Speed and flown acceleration over time, with the limits (the stall bound too)."""
    from pilot.viz import plt, save_figure

    series = _series(run, cells)
    if not series:
        return None
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5), dpi=110, sharex=True)
    for cell, d in series:
        colour, ls = STYLE.get(cell[0], ("0.3", "-"))
        t = np.asarray(d["t"])
        top.plot(t, np.linalg.norm(d["velocity"], axis=1), ls, color=colour,
                 label=_legend(run, cell, d))
        bottom.plot(t, np.linalg.norm(d["acceleration"], axis=1), ls, color=colour)
    d = series[0][1]
    for value in (d["max_speed"], d["min_speed"]):
        if value:
            top.axhline(value, ls="--", color="0.4", lw=0.8)
    if d["max_acceleration"]:
        bottom.axhline(d["max_acceleration"], ls="--", color="0.4", lw=0.8)
    top.set_ylabel("‖v‖ (m/s)")
    bottom.set_ylabel("‖a‖ flown (m/s²)")
    bottom.set_xlabel("t (s)")
    top.legend(fontsize=8)
    platform, arena = series[0][0][1], series[0][0][2]
    top.set_title(f"{arena_label(platform, arena)}, seed {d['seed']} (limits dashed)",
                  fontsize=9)
    return save_figure(fig, path)


def fig_statistical_data(run: Run, cells: Sequence[Cell], path: Path) -> Path | None:
    """Box plots of each successful trial's THS and TCS μ, per arena and row."""
    from pilot.viz import plt, save_figure

    series = _series(run, cells)
    if not series:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=110)
    for ax, key, title in ((axes[0], "ths", "THS: per-trial μ of v_y / v_x"),
                           (axes[1], "tcs", "TCS: per-trial μ of ‖Δu‖ (m/s²)")):
        data = [d[key] or [np.nan] for _, d in series]
        box = ax.boxplot(data, patch_artist=True, showfliers=False)
        for patch, (cell, _) in zip(box["boxes"], series, strict=True):
            patch.set_facecolor(STYLE.get(cell[0], ("0.7", "-"))[0])
            patch.set_alpha(0.5)
        ax.set_xticks(range(1, len(series) + 1),
                      [f"{run.label(c[0])}\n{arena_label(c[1], c[2])}" for c, _ in series],
                      fontsize=7)
        ax.set_title(title, fontsize=9)
    return save_figure(fig, path)


def fig_traj_vx_vy(run: Run, cells: Sequence[Cell], path: Path) -> Path | None:
    from pilot.viz import plt, save_figure

    series = _series(run, cells)
    if not series:
        return None
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), dpi=110, sharex=True)
    for cell, d in series:
        colour, ls = STYLE.get(cell[0], ("0.3", "-"))
        v, t = np.asarray(d["velocity"]), np.asarray(d["t"])
        axes[0].plot(t, v[:, 0], ls, color=colour, label=_legend(run, cell, d))
        axes[1].plot(t, v[:, 1], ls, color=colour)
    axes[0].set_ylabel("v_x (m/s)")
    axes[1].set_ylabel("v_y (m/s)")
    axes[1].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"Dense, seed {series[0][1]['seed']}", fontsize=9)
    return save_figure(fig, path)


FIGURES = {"mc_trajectory": fig_mc_trajectory, "traj_vel_acc_quad": fig_profiles,
           "traj_vel_acc_fix": fig_profiles, "statistical_data": fig_statistical_data,
           "traj_vx_vy": fig_traj_vx_vy}


# -- the report -----------------------------------------------------------------------------

def tables(run: Run, parts: Sequence[str]) -> dict[str, tuple[str, str]]:
    """{part: (Markdown, CSV)} of the tables among ``parts``."""
    out = {}
    for name in parts:
        part = PARTS[name]
        if name == "table1":
            out[name] = table_training(run)
        elif name == "table2":
            out[name] = table_expert(run)
        elif part.kind == "table":
            cells = part.cells
            if name == "table3":
                added = tuple((p, "quadrotor", a) for a in QUAD6
                              for p in run.record.get("planners", []))
                cells = tuple(sorted(cells + added, key=lambda c: QUAD6.index(c[2])))
            out[name] = result_table(run, name, cells)
    return out


def _walls(run: Run) -> str:
    """The run's wall time (each of its runs, a resumed one adding one) and each cell's
    trial time: its trials' seconds in the workers, summed."""
    runs = run.record.get("runs", [])
    wall = sum(r["wall_s"] for r in runs)
    lines = [f"Wall time {wall:.0f} s ({wall / 60:.1f} min) in {len(runs)} run(s): "
             + "; ".join(f"{r['trials']} trials from {r['started_utc']} in {r['wall_s']:.0f} s"
                         for r in runs) + ".", ""] if runs else []
    rows = [[f"`{k}`", f"{v['trial_s']:.0f}", v["finished_utc"],
             f"{v['load_average_at_finish'][0]:.2f}"] for k, v in sorted(run.walls.items())]
    total = sum(v["trial_s"] for v in run.walls.values())
    rows.append(["total", f"{total:.0f} ({total / 60:.1f} min)", "", ""])
    return "\n".join(lines) + _markdown(("cell", "trial time (s)", "finished (UTC)",
                                         "load average (1 min) at finish"), rows)


def report_markdown(run: Run, parts: Sequence[str], rendered: dict[str, tuple[str, str]],
                    figures: dict[str, Path]) -> str:
    r, m = run.record, run.record["machine"]
    versions = ", ".join(f"{k} {v}" for k, v in m["versions"].items() if v)
    lines = ["# The paper's evaluation, regenerated (`pilot paper`)", "",
             f"{r['trials']} trials a cell from seed {r['seed']} (trial i: seed {r['seed']} + "
             f"i). Machine: {m['cpu']}, {m['cores']} cores, {m['system']}, Python "
             f"{m['python']}; {versions}; commit {m['commit'] or 'unknown'}.", "",
             "SR with its 95 % Wilson interval; D2NO, TL and CT are means over successful "
             "trials; \"paper SR vs CI\" says where the paper's SR lies against our "
             "interval. The paper's CTs are from a workstation (Xeon Gold 5218R, RTX A6000, "
             "C++ for EGO-Planner); ours are Python on the machine above. The claims are "
             "checked as `pilot.eval.paper_report` says.", ""]
    for name in parts:
        part = PARTS[name]
        if name in rendered:
            lines += [f"## {part.title}", "", rendered[name][0]]
            claims = claims_markdown(run, name)
            if claims:
                lines += ["The paper's claims, arena by arena:", "", claims]
        elif name in figures:
            lines += [f"## {part.title}", "", f"![{name}](figures/{figures[name].name})", ""]
    lines += ["## Wall time and each cell's trial time", "", _walls(run)]
    return "\n".join(lines)


REDRAWN = ("tables", "figures", "report.md")


def render(root: str | Path, only: Sequence[str] = (), out: str | Path | None = None,
           overwrite: bool = False) -> dict[str, Path]:
    """Write the tables (``tables/<part>.md`` and ``.csv``), the figures
    (``figures/<label>.png``) and ``report.md`` of the run in ``root`` into ``out``
    (default ``root``), from its kept files only; returns what was written.

    ``only`` takes the part names a run takes; a part none of whose cells the run holds is
    refused. An ``out`` other than ``root`` must be empty or absent, or, with ``overwrite``,
    hold a redraw (its tables, figures and report are replaced); it is never another run.
    Everything is checked before a file is written.
    """
    run = load_run(root)
    unknown = [p for p in only if p not in PARTS]
    if unknown:
        raise ConfigError(f"--only: unknown part {unknown[0]!r} (known: {', '.join(PARTS)})")
    empty = [p for p in only if PARTS[p].cells
             and not any(c in run.summaries for c in PARTS[p].cells)]
    if empty:
        raise ConfigError(f"{root}: the run holds no cell of {', '.join(empty)}")
    out = Path(out) if out is not None else Path(root)
    if out.resolve() != Path(root).resolve() and out.exists():
        held = sorted(p.name for p in out.iterdir())
        if (out / "paper.json").exists():
            raise ConfigError(f"{out} holds another pilot paper run; redraw into an empty "
                              f"folder or into the run itself")
        if held and not set(held) <= set(REDRAWN):
            raise ConfigError(f"{out} holds other files ({', '.join(held[:5])}); choose "
                              f"another --out")
        if held and not overwrite:
            raise ConfigError(f"{out} holds a redraw; pass --overwrite to replace it, or "
                              f"choose another --out")
        if overwrite:
            import shutil

            for name in ("tables", "figures"):
                shutil.rmtree(out / name, ignore_errors=True)
    parts = [p for p in PARTS if not only or p in only]
    (out / "tables").mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    rendered = tables(run, parts)
    for name, (md, csv_text) in rendered.items():
        (out / "tables" / f"{name}.md").write_text(f"# {PARTS[name].title}\n\n{md}")
        (out / "tables" / f"{name}.csv").write_text(csv_text)
        written[name] = out / "tables" / f"{name}.md"
    figures = {}
    for name in parts:
        if name in FIGURES:
            path = FIGURES[name](run, PARTS[name].cells, out / "figures" / f"fig_{name}.png")
            if path is not None:
                figures[name] = written[name] = path
    report = out / "report.md"
    report.write_text(report_markdown(run, parts, rendered, figures))
    written["report"] = report
    return written
