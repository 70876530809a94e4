"""Every table in README.md and docs/ is generated from committed files and agrees with them."""

from __future__ import annotations

import json
import re

import pytest

from pilot.eval import tables
from pilot.eval.report import table_markdown

DOCS = tables.doc_files()
RUNS = tables.committed_runs()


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


def _block(path, name: str) -> str:
    found = [body for n, body in tables.blocks(path.read_text()) if n == name]
    assert found, f"{path.name} has no block {name!r}"
    return found[0]


def test_docs_exist():
    assert [p.name for p in DOCS][:1] == ["README.md"]
    names = {p.name for p in DOCS}
    for doc in ("expert.md", "student.md", "results.md", "benchmarks.md", "formats.md",
                "deployment.md", "arenas.md"):
        assert doc in names


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_block_matches_its_files(path):
    text = path.read_text()
    for name, body in tables.blocks(text):
        assert name in tables.TABLES, f"{path.name}: unknown table {name!r}"
        assert body == tables.render(name), (
            f"{path.name}: table {name!r} is stale; run `python -m pilot.eval.tables`")
    assert text.count("<!-- table: ") == text.count("<!-- /table -->") == \
        len(list(tables.blocks(text))), f"{path.name}: unbalanced table markers"


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_no_table_outside_a_block(path):
    lines = _table_lines_outside_blocks(path.read_text())
    assert not lines, (f"{path.name}: markdown table rows outside a generated block at lines "
                       f"{lines[:5]}; generate them (pilot.eval.tables) or write them as prose")


def test_check_command_agrees():
    assert tables.stale_blocks() == []
    assert tables.main(["--check"]) == 0


def test_check_names_a_stale_block(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text("<!-- table: bench_train -->\n| x |\n<!-- /table -->\n"
                                        "<!-- table: nosuch -->\n<!-- /table -->\n")
    (tmp_path / "benchmarks" / "results").mkdir(parents=True)
    source = tables.ROOT / "benchmarks" / "results" / "bench_train.json"
    (tmp_path / "benchmarks" / "results" / "bench_train.json").write_text(source.read_text())
    assert tables.stale_blocks(tmp_path) == ["README.md: bench_train", "README.md: nosuch"]
    assert tables.main(["--check", "--root", str(tmp_path)]) == 1
    assert tables.main(["--root", str(tmp_path)]) == 1  # rewrites the known block only
    assert tables.stale_blocks(tmp_path) == ["README.md: nosuch"]
    body = _block(tmp_path / "README.md", "bench_train")
    assert body == tables.render("bench_train", tmp_path)


def test_headline_runs_are_committed():
    committed = {f"{p.parent.name}/{p.name}" for p in RUNS}
    for arena in tables.QUADROTOR_ARENAS:
        assert f"expert/quadrotor_{arena}" in committed
        assert f"pilot/quadrotor_{arena}" in committed
    for arena in tables.FIXEDWING_ARENAS:
        assert f"expert/fixedwing_{arena}" in committed


@pytest.mark.parametrize("run", RUNS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_run_files_agree(run):
    """summary.json, config.json and table.md of one run describe the same evaluation, and
    machine.json holds its wall time."""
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
    assert (run / "table.md").read_text() == table_markdown([summary]), (
        "table.md differs from its summary.json (if pilot.eval.report's layout changed, "
        "rewrite it with pilot.eval.report.write_table)")
    assert tables.load_machine()["runs"][f"{run.parent.name}/{run.name}"]["wall_s"] > 0


def test_results_tables_show_each_runs_sr():
    """The property the docs rest on: each row's SR (and D2NO) is that run's summary.json."""
    results = tables.ROOT / "docs" / "results.md"
    expert = _rows(_block(results, "expert"))
    runs = [("quadrotor", a) for a in tables.QUADROTOR_ARENAS]
    runs += [("fixedwing", a) for a in tables.FIXEDWING_ARENAS + tables.FIXEDWING_HARD]
    assert len(expert) == len(runs) == 12
    for row, (platform, arena) in zip(expert, runs, strict=True):
        s = tables.load_summary("expert", platform, arena)
        assert row[0] == tables.arena_label(platform, arena)
        assert row[2] == f"{s['sr']:.0f}" and row[3] == f"{s['d2no']:.3f}"
    student = _rows(_block(results, "student"))  # two rows per arena: pilot, pilot-paper
    assert len(student) == 12
    for i, arena in enumerate(tables.QUADROTOR_ARENAS):
        for row, directory in zip(student[2 * i:2 * i + 2], ("pilot", "pilot-paper"),
                                  strict=True):
            s = tables.load_summary(directory, "quadrotor", arena)
            assert row[2] == f"{s['sr']:.0f}" and row[-1] == f"{s['over_accel_pct']:.2f}"
    story = _rows(_block(results, "generalization"))
    for row, arena in zip(story, tables.QUADROTOR_ARENAS, strict=True):
        for cell, (directory, _) in zip(row[1:-1], tables.STORY, strict=True):
            s = tables.load_summary(directory, "quadrotor", arena)
            lo, hi = tables.wilson(s["outcomes"]["success"], s["trials"])
            assert cell == f"{s['sr']:.0f} [{lo:.0f}, {hi:.0f}]"


def test_headline_sets_ours_beside_the_paper():
    rows = _rows(_block(tables.ROOT / "README.md", "headline"))
    assert len(rows) == len(tables.QUADROTOR_ARENAS)
    for row, arena in zip(rows, tables.QUADROTOR_ARENAS, strict=True):
        assert row[0] == tables.arena_label("quadrotor", arena)
        assert row[1] == f"{tables.load_summary('expert', 'quadrotor', arena)['sr']:.0f}"
        assert row[2].split()[0] == f"{tables.load_summary('pilot', 'quadrotor', arena)['sr']:.0f}"
        assert row[4] == f"{tables.load_summary('pilot-paper', 'quadrotor', arena)['sr']:.0f}"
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
    from pilot.eval.tables import wilson

    z = 1.959964
    lo, hi = (x / 100 for x in wilson(k, n))
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    for p in (lo, hi):
        if 0.0 < p < 1.0:
            assert abs(k / n - p) == pytest.approx(z * (p * (1 - p) / n) ** 0.5, abs=1e-9)
    assert (lo == 0.0) == (k == 0) and (hi == 1.0) == (k == n)
