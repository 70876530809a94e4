"""The depth guard's validation runs and its default rule (README.md): ``python
lab/depth-guard/validate.py``.

Flies the shipped ``pilot`` with and without ``guard=true`` at ``--seed 5000`` (100 trials,
2 workers) in the six evaluation arenas and the four held-out families into
``out/depth-guard/``, copies each run's ``summary.json`` and ``config.json`` to
``validation/<run>/quadrotor_<arena>/`` here, and writes the rule's verdict to
``decision.json``. A cell already copied is not flown again.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
ARENAS = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap",
          "colonnade", "stairwell", "room", "undergrowth")
# "pilot" flew before the guard became its default (so without it); guard=false says so now
RUNS = {"pilot": ["--planner-option", "guard=false"],
        "pilot-guard": ["--planner-option", "guard=true"]}
MAX_LOSS, MAX_OVER_ACCEL_PCT = 2, 1.0


def fly(run: str, arena: str) -> dict:
    target = HERE / "validation" / run / f"quadrotor_{arena}"
    if not (target / "summary.json").exists():
        out = ROOT / "out" / "depth-guard" / run / arena
        subprocess.run(["pilot", "evaluate", "--planner", "pilot", *RUNS[run], "--arena", arena,
                        "--trials", "100", "--seed", "5000", "--workers", "2", "--no-progress",
                        "--overwrite", "--out", str(out)], cwd=ROOT, check=True)
        target.mkdir(parents=True, exist_ok=True)
        for name in ("summary.json", "config.json"):
            shutil.copy(out / name, target / name)
    return json.loads((target / "summary.json").read_text())


def main() -> None:
    cells = {arena: {run: fly(run, arena) for run in RUNS} for arena in ARENAS}
    success = {run: {a: cells[a][run]["outcomes"]["success"] for a in ARENAS} for run in RUNS}
    losses = {a: success["pilot"][a] - success["pilot-guard"][a] for a in ARENAS}
    over = {a: cells[a]["pilot-guard"]["over_accel_pct"] for a in ARENAS}
    checks = {"more_successes": sum(success["pilot-guard"].values())
              > sum(success["pilot"].values()),
              "no_cell_loses_more_than_2": max(losses.values()) <= MAX_LOSS,
              "over_acceleration_at_most_1_pct": max(over.values()) <= MAX_OVER_ACCEL_PCT}
    decision = {"seed": 5000, "trials": 100, "success": success, "losses": losses,
                "guard_over_accel_pct": over, "checks": checks,
                "guard_becomes_default": all(checks.values())}
    (HERE / "decision.json").write_text(json.dumps(decision, indent=1) + "\n")
    print(json.dumps(decision, indent=1))


if __name__ == "__main__":
    main()
