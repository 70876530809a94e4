"""pilot paper: the grid, a toy run end to end, resume and refusal, --from redrawing to the
same table bytes, the claims' verdicts, and the committed run under results/paper."""

import json
from pathlib import Path

import pytest

from pilot.cli import main
from pilot.errors import ConfigError
from pilot.eval import paper_report
from pilot.eval.paper import PARTS, ROWS, PaperConfig, cell_cost, cell_dir, run
from pilot.eval.paper_report import CLAIMS, Claim, load_run, paper_vs_interval, render, verdict

ROOT = Path(__file__).resolve().parents[2]
TOY = dict(trials=1, only=("traj_vx_vy", "table1", "table2"), workers=1, progress=False)


@pytest.fixture(scope="module")
def toy(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("paper") / "run"
    run(PaperConfig(out=str(out), **TOY))
    render(out, only=TOY["only"])
    return out


def test_every_part_names_known_rows_and_the_paper_has_each_rows_numbers():
    from pilot.eval.paper_numbers import PAPER

    for part in PARTS.values():
        for row, platform, arena in part.cells:
            assert platform in ROWS[row].planners
            if ROWS[row].paper and part.kind == "table":
                assert ROWS[row].paper in PAPER[platform][arena], (row, platform, arena)
    for claim in CLAIMS:
        assert {(claim.row_a, claim.platform, a) for a in claim.arenas} <= \
            set(PARTS[claim.part].cells), claim.text


def test_the_cells_are_each_needed_once_and_the_costliest_come_first():
    cells = PaperConfig(out="x").cells()
    assert len(cells) == len(set(cells)) == 6 * 6 + 2 * 3 + 3 + 3 * 3
    costs = [cell_cost(ROWS[c[0]], c) for c in cells]
    assert costs == sorted(costs, reverse=True)
    assert cells[0] == ("ego", "quadrotor", "narrow_gap") and cells[1][0] == "mpc-all"
    assert cells[-1][0].startswith("pilot")
    assert PaperConfig(out="x", only=("traj_vx_vy",)).cells() == [
        ("pilot-paper", "quadrotor", "dense"), ("pilot-a", "quadrotor", "dense")]


def test_a_toy_run_writes_the_parts_it_was_asked_for(toy):
    for name in ("table1", "table2"):
        assert (toy / "tables" / f"{name}.md").exists() and (toy / "tables" / f"{name}.csv")
    assert (toy / "figures" / "fig_traj_vx_vy.png").stat().st_size > 1000
    assert not (toy / "tables" / "table3.md").exists()
    report = (toy / "report.md").read_text()
    assert "Table I: policy training" in report and "fig_traj_vx_vy.png" in report
    walls = json.loads((toy / "cells.json").read_text())
    assert set(walls) == {"pilot-paper/quadrotor_dense", "pilot-a/quadrotor_dense"}
    figure = json.loads((cell_dir(toy, ("pilot-a", "quadrotor", "dense")) /
                         "figure.json").read_text())
    assert figure["seed"] == 1000 and len(figure["t"]) == len(figure["velocity"]) > 10
    # a cell draws no figures of its own (pilot paper draws them from figure.json)
    assert not list(toy.glob("cells/*/*/*.png"))


@pytest.mark.slow
def test_two_workers_in_one_queue_fly_the_same_cells(toy, tmp_path):
    """The cells' trials share one queue of two workers; each cell's trials equal the
    one-worker run's, timing aside."""
    run(PaperConfig(out=str(tmp_path / "two"), **{**TOY, "workers": 2}))
    for cell in (("pilot-paper", "quadrotor", "dense"), ("pilot-a", "quadrotor", "dense")):
        lines = [[{k: v for k, v in json.loads(line).items() if k != "mean_compute_ms"}
                  for line in (cell_dir(out, cell) / "trials.jsonl").read_text().splitlines()]
                 for out in (toy, tmp_path / "two")]
        assert lines[0] == lines[1] and len(lines[0]) == 1


def test_redrawing_from_the_kept_files_gives_the_same_table_bytes(toy, tmp_path):
    render(toy, out=tmp_path / "a")
    render(toy, out=tmp_path / "b")
    for name in ("table1", "table2", "table3", "table5"):
        a = (tmp_path / "a" / "tables" / f"{name}.md").read_bytes()
        assert a == (tmp_path / "b" / "tables" / f"{name}.md").read_bytes()
    # table5 has its Dense cells from the toy run; the others read "not run"
    table5 = (tmp_path / "a" / "tables" / "table5.md").read_text()
    assert table5.count("not run") == 4 and "| Dense | PILOT | " in table5
    assert (tmp_path / "a" / "tables" / "table1.md").read_bytes() == \
        (toy / "tables" / "table1.md").read_bytes()


def test_an_existing_run_is_refused_and_resume_flies_no_finished_cell(toy):
    with pytest.raises(ConfigError, match="--resume"):
        run(PaperConfig(out=str(toy), **TOY))
    with pytest.raises(ConfigError, match="trials 1, not 2"):
        run(PaperConfig(out=str(toy), resume=True, **{**TOY, "trials": 2}))
    summary = cell_dir(toy, ("pilot-a", "quadrotor", "dense")) / "summary.json"
    before = summary.stat().st_mtime_ns, (toy / "cells.json").read_text()
    run(PaperConfig(out=str(toy), resume=True, **TOY))
    assert (summary.stat().st_mtime_ns, (toy / "cells.json").read_text()) == before


def test_a_cell_interrupted_after_its_last_trial_is_concluded_on_resume(toy, tmp_path):
    """A run stopped between a cell's last recorded trial and its summary flies nothing
    on --resume: the cell is concluded from its recorded trials, to the same summary."""
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(toy, copy)
    cell = cell_dir(copy, ("pilot-a", "quadrotor", "dense"))
    summary = (cell / "summary.json").read_text()
    (cell / "summary.json").unlink()
    (cell / "figure.json").unlink()
    trial = next((cell / "trials").glob("*.npz"))
    before = trial.stat().st_mtime_ns
    run(PaperConfig(out=str(copy), resume=True, **TOY))
    assert (cell / "summary.json").read_text() == summary and (cell / "figure.json").exists()
    assert trial.stat().st_mtime_ns == before  # not flown again
    record = json.loads((copy / "paper.json").read_text())
    assert record["runs"][0]["trials"] == 2 and record["runs"][-1]["trials"] == 0


@pytest.mark.parametrize("argv, message", [
    (["--only", "table9"], "unknown part 'table9'"),
    (["--planners", "rrt-star"], "unknown planner 'rrt-star'"),
    (["--planners", "ego"], "already a row"),
    (["--quick", "--trials", "5"], "--quick"),
    ([], "--out"),
])
def test_bad_arguments_are_one_line(capsys, tmp_path, argv, message):
    out = ["--out", str(tmp_path / "p")] if argv else []
    assert main(["paper", *out, *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_trial_count_outside_its_domain_is_refused(tmp_path):
    for bad, message in (({"trials": 0}, "PaperConfig.trials=0 is outside its domain 1 ≤ x"),
                         ({"workers": 0}, "PaperConfig.workers=0 is outside its domain"),
                         ({"seed": -1}, "PaperConfig.seed=-1 is outside its domain"),
                         ({"trials": "100"}, "trials must be a positive integer")):
        with pytest.raises(ConfigError, match=message):
            PaperConfig(out=str(tmp_path / "p"), **bad)


def test_from_a_directory_that_is_no_run_is_one_line(capsys, tmp_path):
    assert main(["paper", "--from", str(tmp_path)]) == 2
    assert "no paper.json" in capsys.readouterr().err


def _s(successes: int, trials: int = 100, **metrics) -> dict:
    return {"sr": 100 * successes / trials, "trials": trials, **metrics,
            "outcomes": {"success": successes}}


@pytest.mark.parametrize("trials", [4, 10, 14, 19, 24, 69, 75, 100])
def test_a_perfect_or_empty_score_holds_the_papers_100_or_0(trials):
    """All n trials flown: the paper's 100 % is inside our interval, whatever n (float
    rounding once put the upper bound at 99.99999999999999 and the row "paper above")."""
    assert paper_vs_interval(100.0, _s(trials, trials)) == "inside"
    assert paper_vs_interval(0.0, _s(0, trials)) == "inside"


@pytest.mark.parametrize("a, b, word", [
    (100, 60, "holds"), (95, 90, "within noise"), (90, 95, "not reproduced"),
    (60, 100, "contradicted")])
def test_an_sr_claim_is_judged_by_the_two_intervals(a, b, word):
    claim = Claim("table3", "", "pilot-paper", "pilot-s", "sr", "quadrotor", ("dense",))
    assert verdict(claim, _s(a), _s(b)).startswith(word + ":")


def test_a_claim_on_a_mean_knows_which_way_is_better():
    lower = Claim("table3", "", "pilot-paper", "mpc-all", "ct_ms", "quadrotor", ("dense",))
    assert verdict(lower, _s(1, ct_ms=5.0), _s(1, ct_ms=50.0)).startswith("holds")
    higher = Claim("table3", "", "pilot-paper", "ego", "d2no", "quadrotor", ("dense",))
    assert verdict(higher, _s(1, d2no=0.3), _s(1, d2no=0.5)).startswith("not reproduced")
    assert "no successful trial" in verdict(higher, _s(0, d2no=None), _s(1, d2no=0.5))


COMMITTED = ROOT / "results" / "paper"


def test_the_committed_run_redraws_to_its_committed_tables(tmp_path):
    render(COMMITTED, out=tmp_path)
    for md in sorted((COMMITTED / "tables").glob("*")):
        assert (tmp_path / "tables" / md.name).read_bytes() == md.read_bytes(), md.name
    assert (tmp_path / "report.md").read_bytes() == (COMMITTED / "report.md").read_bytes()


def test_the_committed_run_keeps_no_per_step_arrays():
    assert not list(COMMITTED.glob("cells/*/*/trials"))
    assert not list(COMMITTED.glob("cells/*/*/*.png"))
    run_ = load_run(COMMITTED)
    assert run_.summaries and all(s["trials"] == run_.record["trials"]
                                  for s in run_.summaries.values())


def test_the_report_module_documents_the_verdict_words():
    for word in ("holds", "within noise", "not reproduced", "contradicted"):
        assert f"``{word}``" in paper_report.__doc__



def test_table_one_reads_each_students_training_from_its_recipe():
    """The package's own recipes (not a checkout's configs/) give Table I its training
    column: the epochs agree with the shipped model's provenance."""
    from pilot.eval.paper import configs_that_ran
    from pilot.models import shipped_files

    planners = {"quadrotor": "pilot-paper", "fixedwing": "pilot"}
    for platform, student in configs_that_ran()["students"].items():
        training = student["training_config"]
        assert training["learning_rate"] > 0 and training["batch_size"] == 64, platform
        provenance = json.loads(shipped_files(planners[platform], platform)["json"]
                                .read_text())
        assert training["epochs"] == provenance["training"]["epochs"], platform
