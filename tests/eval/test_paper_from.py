"""``pilot paper --from``: the kept files of a run are checked against their schemas before
anything is drawn, the --only parts are a run's, and no other run's folder is written."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from pilot.cli import main

COMMITTED = Path(__file__).resolve().parents[2] / "results" / "paper"
CELL = Path("cells") / "mpc" / "quadrotor_dense"


@pytest.fixture
def run(tmp_path) -> Path:
    """A copy of the committed run's kept files (no tables, figures or report)."""
    root = tmp_path / "run"
    shutil.copytree(COMMITTED, root, ignore=shutil.ignore_patterns("tables", "figures",
                                                                    "report.md"))
    return root


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


def _edit(path: Path, **fields) -> None:
    data = json.loads(path.read_text())
    for key, value in fields.items():
        target, *rest = key.split(".")
        if rest:
            data[target][rest[0]] = value
        else:
            data[key] = value
    path.write_text(json.dumps(data))


def _refused(argv: list[str], capsys, *needles: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pilot: error: "), err
    for needle in needles:
        assert needle in err, err
    return err


@pytest.mark.parametrize(("fields", "needles"), [
    ({"outcomes.success": 101, "outcomes.collision": 0}, ("outcomes count 101",)),
    ({"sr": 50.0}, ("field 'sr'=50.0",)),
    ({"trials": 0}, ("field 'trials'=0",)),
    ({"d2no": "far"}, ("field 'd2no' must be a number",)),
    ({"outcomes.landed": 1}, ("unknown outcome(s) ['landed']",)),
    ({"arena": "sparse"}, ("a summary of quadrotor/sparse in the folder of quadrotor/dense",)),
])
def test_an_inconsistent_summary_is_one_line_naming_file_and_field(run, capsys, fields,
                                                                     needles):
    _edit(run / CELL / "summary.json", **fields)
    before = _snapshot(run)
    _refused(["paper", "--from", str(run)], capsys, str(CELL / "summary.json"), *needles)
    assert _snapshot(run) == before  # nothing drawn


@pytest.mark.parametrize(("fields", "needles"), [
    ({"planner": "ego"}, ("planner 'ego' from seed 1000; the run's row mpc flies 'expert'",)),
    ({"seed": 5}, ("from seed 5",)),
])
def test_a_summary_that_disagrees_with_the_run_is_refused(run, capsys, fields, needles):
    _edit(run / CELL / "summary.json", **fields)
    _refused(["paper", "--from", str(run)], capsys, *needles)


def test_a_figure_file_is_checked_before_anything_is_drawn(run, tmp_path, capsys):
    figure = run / CELL / "figure.json"
    data = json.loads(figure.read_text())
    del data["position"]
    figure.write_text(json.dumps(data))
    _refused(["paper", "--from", str(run), "--out", str(tmp_path / "r")], capsys,
             "figure.json: field 'position' is missing")
    assert not (tmp_path / "r").exists()
    data["position"] = [[0.0, 0.0, 0.0]]  # one point for 83 times
    figure.write_text(json.dumps(data))
    _refused(["paper", "--from", str(run)], capsys, "not one 2- or 3-vector for each")


def test_a_cell_of_no_arena_or_a_wall_time_of_no_row_is_refused(run, capsys):
    (run / CELL).rename(run / "cells" / "mpc" / "quadrotor_forest")
    _refused(["paper", "--from", str(run)], capsys, "no quadrotor arena 'forest'")
    (run / "cells" / "mpc" / "quadrotor_forest").rename(run / CELL)
    _edit(run / "cells.json", **{"nope/quadrotor_dense": {
        "trial_s": 1.0, "finished_utc": "x", "load_average_at_finish": [0.0]}})
    _refused(["paper", "--from", str(run)], capsys, "rows ['nope'] are not the run's")


def test_a_renamed_cell_folder_or_row_is_one_line(run, capsys):
    (run / CELL).rename(run / "cells" / "mpc" / "dense")
    _refused(["paper", "--from", str(run)], capsys, "cell folder is PLATFORM_ARENA")
    (run / "cells" / "mpc").rename(run / "cells" / "mpc2")
    _refused(["paper", "--from", str(run)], capsys, "row 'mpc2' is not one of the run's")


def test_a_malformed_record_or_wall_file_is_one_line(run, capsys):
    _edit(run / "cells.json", **{"mpc/quadrotor_dense": {"trial_s": -1}})
    _refused(["paper", "--from", str(run)], capsys, "cells.json", "trial_s")
    shutil.copy(COMMITTED / "cells.json", run / "cells.json")
    _edit(run / "paper.json", trials=True)
    _refused(["paper", "--from", str(run)], capsys, "paper.json", "'trials'")


def test_only_takes_a_runs_part_names_and_parts_the_run_holds(run, capsys):
    _refused(["paper", "--from", str(run), "--only", "table9"], capsys, "unknown part")
    _refused(["paper", "--from", str(run), "--only", "table3,"], capsys, "comma-separated")
    shutil.rmtree(run / "cells" / "pilot-a")
    shutil.rmtree(run / "cells" / "pilot-paper" / "quadrotor_dense")
    _refused(["paper", "--from", str(run), "--only", "traj_vx_vy"], capsys,
             "holds no cell of traj_vx_vy")
    assert main(["paper", "--from", str(run), "--only", "table3"]) == 0
    assert (run / "tables" / "table3.md").exists()


def test_flying_flags_are_refused_with_from(run, capsys):
    for flags in (["--trials", "5"], ["--quick"], ["--resume"], ["--planners", "straight"]):
        _refused(["paper", "--from", str(run), *flags], capsys, "without flying", flags[0])


def test_another_runs_folder_is_never_written_and_a_redraw_needs_overwrite(run, tmp_path,
                                                                           capsys):
    other = tmp_path / "other"
    shutil.copytree(run, other)
    before = _snapshot(other)
    _refused(["paper", "--from", str(run), "--out", str(other), "--overwrite"], capsys,
             "holds another pilot paper run")
    assert _snapshot(other) == before

    redraw = tmp_path / "redraw"
    assert main(["paper", "--from", str(run), "--out", str(redraw), "--only", "table3"]) == 0
    first = _snapshot(redraw)
    _refused(["paper", "--from", str(run), "--out", str(redraw)], capsys,
             "holds a redraw; pass --overwrite")
    assert _snapshot(redraw) == first
    assert main(["paper", "--from", str(run), "--out", str(redraw), "--only", "table4",
                 "--overwrite"]) == 0
    assert sorted(p.name for p in (redraw / "tables").iterdir()) == ["table4.csv",
                                                                     "table4.md"]
    (redraw / "notes.txt").write_text("mine")
    _refused(["paper", "--from", str(run), "--out", str(redraw), "--overwrite"], capsys,
             "holds other files")
