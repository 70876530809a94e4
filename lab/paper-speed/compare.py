"""Two `pilot paper` runs side by side, cell by cell: each cell's successes in both, whether
the first run's SR lies inside the second's 95 % Wilson interval, and the share of trials
(same seed) whose outcome is the same.

    python lab/paper-speed/compare.py snapshot RUN [ROW=EVALUATIONS ...] OUT.json
    python lab/paper-speed/compare.py compare BEFORE.json RUN OUT.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from pilot.eval.metrics import wilson


def snapshot(run: Path) -> dict:
    """Each cell's successes, trials and outcome by seed."""
    cells = {}
    for summary in sorted(run.glob("cells/*/*/summary.json")):
        lines = (summary.parent / "trials.jsonl").read_text().splitlines()
        outcomes = {str(t["seed"]): t["outcome"] for t in map(json.loads, lines)}
        cells[f"{summary.parent.parent.name}/{summary.parent.name}"] = {
            "successes": sum(o == "success" for o in outcomes.values()),
            "trials": len(outcomes), "outcomes": outcomes}
    return cells


def summaries(folder: Path, row: str) -> dict:
    """The cells of ``pilot evaluate`` runs that kept only their summaries (no outcomes)."""
    return {f"{row}/{s.parent.name}": {"successes": json.loads(s.read_text())["outcomes"]
                                       ["success"], "trials": json.loads(s.read_text())
                                       ["trials"], "outcomes": None}
            for s in sorted(folder.glob("*/summary.json"))}


def compare(before: dict, after: dict) -> dict:
    rows = {}
    for cell in sorted(set(before) & set(after)):
        a, b = before[cell], after[cell]
        n, wins_a, wins_b = b["trials"], a["successes"], b["successes"]
        same = None if a["outcomes"] is None else \
            sum(a["outcomes"][s] == o for s, o in b["outcomes"].items()) / n
        lo, hi = (x / 100 for x in wilson(wins_b, n))
        rows[cell] = {"before": wins_a, "after": wins_b, "trials": n,
                      "after_interval": [round(100 * lo, 1), round(100 * hi, 1)],
                      "before_inside": bool(lo <= wins_a / n <= hi),
                      "same_outcome": same}
    inside = sum(r["before_inside"] for r in rows.values())
    shares = [r["same_outcome"] for r in rows.values() if r["same_outcome"] is not None]
    return {"cells": len(rows), "before_inside_after_interval": inside,
            "same_outcome_share": round(sum(shares) / max(len(shares), 1), 4), "rows": rows}


if __name__ == "__main__":
    if sys.argv[1] == "snapshot":  # ROW=DIR: that row's cells from evaluations instead
        result = snapshot(Path(sys.argv[2]))
        for extra in sys.argv[3:-1]:
            row, folder = extra.split("=")
            result.update(summaries(Path(folder), row))
    else:
        result = compare(json.loads(Path(sys.argv[2]).read_text()),
                         snapshot(Path(sys.argv[3])))
    Path(sys.argv[-1]).write_text(json.dumps(result, indent=1) + "\n")
