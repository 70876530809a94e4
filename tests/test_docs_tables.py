"""Every generated table in README.md, docs/ and lab/ agrees with the files that
tools/tables.py declares for it; the product's pages render only from the product's files;
no markdown table is written by hand; the committed runs' files agree with each other."""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

from pilot.eval.metrics import wilson
from pilot.eval.report import table_markdown

ROOT = Path(__file__).resolve().parents[1]


def _load_tables():
    spec = importlib.util.spec_from_file_location("docs_tables", ROOT / "tools" / "tables.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


tables = _load_tables()
DOCS = tables.doc_files()
PRODUCT = tables.product_files()
RUNS = tables.committed_runs()
VALIDATION = tables.validation_runs()
#: pages another part of the project writes (their generated blocks are checked, the rest of
#: these rules are theirs)
NOT_OURS = {"design.md"}


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT))


def _table_lines_outside_blocks(text: str) -> list[int]:
    """Line numbers (1-based) of markdown table rows outside generated blocks and code."""
    found, in_block, in_code = [], False, False
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            in_code = not in_code
        elif line.startswith("<!-- table: "):
            in_block = True
        elif line.startswith("<!-- /table -->"):
            in_block = False
        elif not (in_block or in_code) and re.match(r"\s*\|.*\|\s*$", line):
            found.append(number)
    return found


def _rows(body: str) -> list[list[str]]:
    """The data rows of a markdown table, as stripped cells."""
    lines = [line for line in body.splitlines() if line.startswith("|")][2:]
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in lines]


def _block(path: Path, name: str) -> str:
    found = [body for n, body in tables.blocks(path.read_text()) if n == name]
    assert found, f"{path.name} has no block {name!r}"
    return found[0]


def test_the_pages_exist():
    names = {_name(p) for p in DOCS}
    for page in ("README.md", "results/README.md", "lab/README.md", "docs/results.md",
                 "docs/paper.md", "docs/student.md", "docs/training.md", "docs/baselines.md",
                 "docs/deployment.md", "docs/ros2.md", "docs/formats.md", "docs/arenas.md",
                 "docs/expert.md", "docs/simulation.md", "docs/benchmarks.md",
                 "docs/getting-started.md"):
        assert page in names, page


@pytest.mark.parametrize("path", DOCS, ids=_name)
def test_every_block_matches_its_files(path):
    text = path.read_text()
    for name, body in tables.blocks(text):
        assert name in tables.TABLES, f"{_name(path)}: unknown table {name!r}"
        assert body == tables.render(name), (
            f"{_name(path)}: table {name!r} is stale; run `python tools/tables.py`")
    assert text.count("<!-- table: ") == text.count("<!-- /table -->") == \
        len(list(tables.blocks(text))), f"{_name(path)}: unbalanced table markers"


@pytest.mark.parametrize("path", [p for p in DOCS if p.name not in NOT_OURS], ids=_name)
def test_no_table_outside_a_block(path):
    lines = _table_lines_outside_blocks(path.read_text())
    assert not lines, (f"{_name(path)}: markdown table rows outside a generated block at "
                       f"lines {lines[:5]}; declare them in tools/tables.py or write prose")


@pytest.mark.parametrize("path", PRODUCT, ids=_name)
def test_product_pages_render_from_the_products_files(path):
    """README.md, results/ and docs/ show the shipped planners' runs and the benchmarks,
    never an experiment's files (those live in lab/, whose pages may read both)."""
    for name, _ in tables.blocks(path.read_text()):
        read = tables.TABLES[name].folders()
        assert not [f for f in read if f.startswith("lab")], (name, read)


# page sizes and citations: tests/test_repository.py (over every tracked file)


def test_check_command_agrees():
    assert tables.stale_blocks() == []
    assert tables.main(["--check"]) == 0


def test_check_names_a_stale_block(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text("<!-- table: bench_train -->\n| x |\n<!-- /table -->\n"
                                        "<!-- table: nosuch -->\n<!-- /table -->\n")
    (tmp_path / "benchmarks" / "results").mkdir(parents=True)
    source = ROOT / "benchmarks" / "results" / "bench_train.json"
    (tmp_path / "benchmarks" / "results" / "bench_train.json").write_text(source.read_text())
    assert tables.stale_blocks(tmp_path) == ["README.md: bench_train", "README.md: nosuch"]
    assert tables.main(["--check", "--root", str(tmp_path)]) == 1
    assert tables.main(["--root", str(tmp_path)]) == 1  # rewrites the known block only
    assert tables.stale_blocks(tmp_path) == ["README.md: nosuch"]
    assert _block(tmp_path / "README.md", "bench_train") == tables.render("bench_train",
                                                                          tmp_path)


def test_every_declared_table_renders_and_reads_files_that_exist():
    for name, table in tables.TABLES.items():
        assert tables.render(name).startswith("\n|"), name
        for folder in table.folders():
            assert (ROOT / folder).exists(), (name, folder)


def test_headline_runs_are_committed():
    committed = {f"{p.parent.name}/{p.name}" for p in RUNS
                 if p.parent.parent == ROOT / "results"}
    for arena in tables.QUADROTOR_ARENAS:
        for planner in ("expert", "pilot", "pilot-paper", "pilot-s", "ego", "navrl"):
            assert f"{planner}/quadrotor_{arena}" in committed
    for arena in tables.FIXEDWING_ARENAS:
        for planner in ("expert", "pilot", "pilot-s"):
            assert f"{planner}/fixedwing_{arena}" in committed


def _agree(run: Path) -> dict:
    summary = json.loads((run / "summary.json").read_text())
    config = json.loads((run / "config.json").read_text())
    # the directory is the planner's name, or a label that starts with it (pilot-paper-dagger)
    assert summary["planner"] == config["planner"]
    assert run.parent.name.startswith(summary["planner"])
    assert run.name == f"{summary['platform']}_{summary['arena']}"
    for key in ("platform", "arena", "trials", "seed"):
        assert config[key] == summary[key], key
    assert summary["trials"] == sum(summary["outcomes"].values())
    assert summary["sr"] == pytest.approx(100 * summary["outcomes"]["success"]
                                          / summary["trials"])
    return summary


@pytest.mark.parametrize("run", RUNS, ids=_name)
def test_run_files_agree(run):
    """summary.json, config.json and table.md of one run describe the same evaluation, and
    its results folder's machine.json holds its wall time."""
    summary = _agree(run)
    assert summary["seed"] == 1000
    assert (run / "table.md").read_text() == table_markdown([summary]), (
        "table.md differs from its summary.json (if pilot.eval.report's layout changed, "
        "rewrite it with pilot.eval.report.write_table)")
    machine = json.loads(tables.machine_file(run).read_text())
    assert machine["runs"][f"{run.parent.name}/{run.name}"]["wall_s"] > 0


@pytest.mark.parametrize("run", VALIDATION, ids=_name)
def test_validation_run_files_agree(run):
    summary = _agree(run)
    assert summary["seed"] == int(run.parent.parent.name.removeprefix("validation-"))


def test_results_keeps_only_the_products_runs():
    """results/ holds the pilot paper run, the robustness run and the shipped planners'
    headline runs."""
    shipped = {"expert", "pilot", "pilot-paper", "pilot-s", "pilot-a", "pilot-h5", "pilot-h15",
               "pilot-geofence", "pilot-noguard", "pilot-paper-nolimits", "ego", "navrl",
               "straight"}
    folders = {p.name for p in (ROOT / "results").iterdir() if p.is_dir()}
    assert folders <= shipped | {"paper", "robustness"}, folders - shipped
    machine = json.loads((ROOT / "results" / "machine.json").read_text())
    assert {k.split("/")[0] for k in machine["runs"]} <= shipped


def test_results_tables_show_each_runs_sr():
    """The property the docs rest on: each row's SR (and D2NO) is that run's summary.json."""
    results = ROOT / "docs" / "results.md"
    expert = _rows(_block(results, "expert"))
    runs = [("quadrotor", a) for a in tables.QUADROTOR_ARENAS]
    runs += [("fixedwing", a) for a in tables.FIXEDWING_ARENAS + tables.FIXEDWING_HARD]
    assert len(expert) == len(runs) == 12
    for row, (platform, arena) in zip(expert, runs, strict=True):
        s = tables.load_summary("results/expert", platform, arena)
        assert row[0] == tables.arena_label(platform, arena)
        assert row[2] == f"{s['sr']:.0f}" and row[3] == f"{s['d2no']:.3f}"
    student = _rows(_block(results, "student"))  # two rows per arena: pilot, pilot-paper
    assert len(student) == 12
    for i, arena in enumerate(tables.QUADROTOR_ARENAS):
        for row, directory in zip(student[2 * i:2 * i + 2], ("pilot", "pilot-paper"),
                                  strict=True):
            s = tables.load_summary(f"results/{directory}", "quadrotor", arena)
            assert row[2] == f"{s['sr']:.0f}" and row[-1] == f"{s['over_accel_pct']:.2f}"


def test_headline_sets_ours_beside_the_paper():
    rows = _rows(_block(ROOT / "README.md", "headline"))
    assert len(rows) == len(tables.QUADROTOR_ARENAS)
    for row, arena in zip(rows, tables.QUADROTOR_ARENAS, strict=True):
        def sr(planner: str, arena: str = arena) -> str:
            return f"{tables.load_summary(f'results/{planner}', 'quadrotor', arena)['sr']:.0f}"

        assert row[0] == tables.arena_label("quadrotor", arena)
        assert row[1] == sr("expert")
        assert row[2].split()[0] == sr("pilot")
        assert row[4] == sr("pilot-paper")
        assert float(row[5]) == tables.PAPER["quadrotor"][arena]["MPC"][0]
        assert float(row[6]) == tables.PAPER["quadrotor"][arena]["PILOT"][0]


def test_sig_figures():
    assert tables.sig(2.6956) == "2.70"
    assert tables.sig(288.74) == "289"
    assert tables.sig(0.005085, 2) == "0.0051"
    assert tables.sig(1611.2) == "1611"
    assert tables.sig(None) == "-"


@pytest.mark.parametrize(("k", "n"), [(0, 100), (1, 100), (50, 100), (98, 100), (100, 100),
                                      (3, 7)])
def test_wilson_bounds_are_the_roots_of_the_score_equation(k, n):
    """Each bound p of the Wilson interval solves |k/n − p| = z √(p(1 − p)/n)."""
    z = 1.959964
    lo, hi = (x / 100 for x in wilson(k, n))
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    for p in (lo, hi):
        if 0.0 < p < 1.0:
            assert abs(k / n - p) == pytest.approx(z * (p * (1 - p) / n) ** 0.5, abs=1e-9)
    assert (lo == 0.0) == (k == 0) and (hi == 1.0) == (k == n)
