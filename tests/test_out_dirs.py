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
