"""pilot.eval.robustness: the grid's cells, its record agreeing with the cells' summaries,
its tables and figure, resuming, and its CLI's one-line refusals (at toy scale: the
straight planner, one trial a cell)."""

from __future__ import annotations

import json

import pytest

from pilot.cli import main
from pilot.eval import robustness
from pilot.eval.robustness import AXES, Axis, RobustnessConfig, cells, collect, run, tables


@pytest.fixture
def toy(monkeypatch):
    """The straight planner only, wind 0 / 3 and compute 1 (in this process: one worker)."""
    monkeypatch.setattr(robustness, "PLANNERS", ("straight",))
    monkeypatch.setattr(robustness, "SCENES", ("wood",))
    monkeypatch.setattr(robustness, "AXES", {
        "wind": Axis("wind", "m/s", (0, 3), lambda s: {"wind_mps": s, "turbulence": True}),
        "compute": Axis("compute", "×", (1,), lambda s: {"latency_factor": s})})


def test_the_full_grid_has_a_calm_cell_and_every_nonzero_strength_per_planner():
    grid = cells()
    per_planner = 1 + sum(sum(1 for s in a.strengths if s) for a in AXES.values()) + \
        len(robustness.SCENES)
    assert len(grid) == len(robustness.PLANNERS) * per_planner
    assert ("pilot", "calm", 0) in grid and ("expert", "wind", 6) in grid
    assert ("ego", "scene", "indoor") in grid
    assert not any(axis != "calm" and s == 0 for _, axis, s in grid)


def test_a_toy_run_writes_a_record_that_agrees_with_its_cells_and_resumes(toy, tmp_path):
    out = tmp_path / "rb"
    run(RobustnessConfig(out=str(out), trials=2, workers=1, progress=False))
    record = json.loads((out / "robustness.json").read_text())
    assert record["cells"] == collect(out)
    assert [(c["axis"], c["strength"], c["arena"]) for c in record["cells"]] == [
        ("calm", 0, "dense"), ("wind", 3, "dense"), ("compute", 1, "dense"),
        ("scene", "wood", "wood")]
    wind = next(c for c in record["cells"] if c["axis"] == "wind")
    assert wind["world"] == {"wind_mps": 3.0, "turbulence": True}
    assert (out / "robustness.png").stat().st_size > 0
    assert (out / "robustness.md").read_text() == tables(record)
    assert "| 0 | " in tables(record) and "| 3 | " in tables(record)
    assert "| wood | " in tables(record)
    # the calm cell is calm: the same trials as a plain evaluation
    calm = json.loads((out / "straight" / "calm" / "summary.json").read_text())
    assert "world" not in calm
    # resumed: nothing is flown again, the record keeps both runs
    run(RobustnessConfig(out=str(out), trials=2, workers=1, progress=False, resume=True))
    again = json.loads((out / "robustness.json").read_text())
    assert again["cells"] == record["cells"] and len(again["runs"]) == 2
    assert again["runs"][-1]["trials"] == 0


def test_a_second_run_into_the_same_folder_is_refused(toy, tmp_path, capsys):
    out = tmp_path / "rb"
    run(RobustnessConfig(out=str(out), trials=1, workers=1, progress=False))
    assert main(["robustness", "--out", str(out), "--trials", "1", "--no-progress"]) == 2
    assert "already holds a robustness run" in capsys.readouterr().err
    assert main(["robustness", "--out", str(out), "--trials", "2", "--resume",
                 "--no-progress"]) == 2
    assert "was run with trials 1, not 2" in capsys.readouterr().err


def test_quick_and_trials_together_are_one_line(capsys, tmp_path):
    assert main(["robustness", "--out", str(tmp_path), "--quick", "--trials", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--quick is 10 trials a cell" in err[0]


def test_the_committed_run_agrees_with_its_cells():
    """results/robustness: the record's rows are its cells' summaries, every cell there."""
    from pathlib import Path

    out = Path(__file__).resolve().parents[2] / "results" / "robustness"
    record = json.loads((out / "robustness.json").read_text())
    assert record["cells"] == collect(out)
    assert record["trials"] == 100 and len(record["cells"]) == len(cells())
