"""A command never writes into a folder that holds something else: another run without
--overwrite, or files that are not its own at all; a refusal leaves the folder as it was."""

from __future__ import annotations

import json
from pathlib import Path

from pilot.cli import main


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


def _refused(argv: list[str], capsys, needle: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err


def test_arena_rewrites_the_same_arena_and_refuses_another_or_foreign_files(tmp_path, capsys):
    out = tmp_path / "a"
    arena = ["arena", "--name", "sparse", "--out", str(out)]
    assert main([*arena, "--seed", "1"]) == 0
    assert main([*arena, "--seed", "1"]) == 0  # the same arena: the same run
    before = _snapshot(out)
    _refused([*arena, "--seed", "2"], capsys, "holds an arena of other settings")
    assert _snapshot(out) == before
    assert main([*arena, "--seed", "2", "--overwrite"]) == 0
    (out / "mine.txt").write_text("notes")
    _refused([*arena, "--seed", "2", "--overwrite"], capsys, "holds other files (mine.txt)")
    (tmp_path / "f").write_text("")
    _refused(["arena", "--out", str(tmp_path / "f")], capsys, "is a file")


def test_demo_refuses_a_demo_of_other_settings_or_foreign_files_before_flying(tmp_path,
                                                                             capsys):
    out = tmp_path / "d"
    out.mkdir()
    (out / "summary.json").write_text(json.dumps({"arena": "dense", "trials": 5,
                                                  "seed": 7, "checkpoint": "shipped"}))
    before = _snapshot(out)
    _refused(["demo", "--out", str(out), "--no-progress"], capsys,
             "holds a demo of other settings; pass --overwrite")
    assert _snapshot(out) == before
    (out / "thesis.tex").write_text("")
    _refused(["demo", "--out", str(out), "--overwrite"], capsys, "holds other files")


def test_evaluate_and_train_refuse_a_folder_of_other_files(tmp_path, capsys):
    out = tmp_path / "u"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    _refused(["evaluate", "--planner", "straight", "--trials", "1", "--no-progress",
              "--out", str(out)], capsys, "holds other files (notes.txt)")
    config = tmp_path / "t.yaml"
    config.write_text(f"dataset: {tmp_path / 'none.zarr'}\nout: {out}\n")
    _refused(["train", "--config", str(config)], capsys, "holds other files (notes.txt)")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_train_refuses_the_folder_of_an_evaluation(tmp_path, capsys):
    out = tmp_path / "e"
    assert main(["evaluate", "--planner", "straight", "--trials", "1", "--no-progress",
                 "--vehicle-option", "mode=point_mass", "--arena", "sparse",
                 "--out", str(out)]) == 0
    before = _snapshot(out)
    config = tmp_path / "t.yaml"
    config.write_text(f"dataset: {tmp_path / 'none.zarr'}\nout: {out}\n")
    _refused(["train", "--config", str(config)], capsys, "holds other files")
    assert _snapshot(out) == before


def test_dagger_reads_its_checkpoint_before_writing_its_run(small_store, tmp_path, capsys):
    (tmp_path / "bad.safetensors").write_bytes(b"garbage")
    config = tmp_path / "d.yaml"
    config.write_text(f"data: [{small_store}]\ninit: {tmp_path / 'bad.safetensors'}\n"
                      f"train: {{epochs: 1}}\nout: {tmp_path / 'run'}\n")
    _refused(["dagger", "--config", str(config), "--no-progress"], capsys,
             "not a readable safetensors file")
    assert not (tmp_path / "run").exists()
