"""What a command writes by default into a checkout is ignored by git: running the README's
commands leaves ``git status`` clean."""

from __future__ import annotations

import subprocess
from pathlib import Path

from pilot.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]


def _default_outputs() -> dict[str, str]:
    """Each command's default ``--out`` (from the parser itself, so a new default is
    checked too)."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    outputs = {}
    for name, command in sub.choices.items():
        for action in command._actions:
            if action.dest == "out" and isinstance(action.default, str):
                outputs[name] = action.default
    return outputs


def test_every_default_output_is_ignored():
    outputs = _default_outputs()
    assert {"demo", "export", "evaluate", "arena", "collect"} <= set(outputs)
    for command, out in outputs.items():
        ignored = subprocess.run(["git", "check-ignore", "-q", "--no-index", out], cwd=ROOT)
        assert ignored.returncode == 0, f"pilot {command}'s default --out {out} is not ignored"
