"""Copy a ``pilot paper`` run's kept files into ``results/paper`` and redraw it there:
``python tools/ship_paper.py [RUN]`` (default ``out/paper``, made by
``pilot paper --out out/paper --workers 2``).

Kept: ``paper.json``, ``cells.json`` and each cell's ``config.json``, ``summary.json``,
``trials.jsonl`` and ``figure.json``; not the per-step arrays (``trials/``) or the cells' own
figures. Then ``pilot paper --from results/paper`` writes the tables, figures and report, and
``python tools/tables.py`` the docs.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from pilot.eval.paper_report import render

ROOT = Path(__file__).resolve().parents[1]
KEPT = ("config.json", "summary.json", "trials.jsonl", "figure.json")


def ship(run: Path, target: Path = ROOT / "results" / "paper") -> None:
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    for name in ("paper.json", "cells.json"):
        shutil.copy(run / name, target / name)
    for summary in sorted(run.glob("cells/*/*/summary.json")):
        cell = summary.parent
        into = target / cell.relative_to(run)
        into.mkdir(parents=True)
        for name in KEPT:
            shutil.copy(cell / name, into / name)
    render(target)


if __name__ == "__main__":
    ship(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "out" / "paper")
