"""The expert's clearance check: its validation runs and its default rule (README.md):
``python lab/expert-clearance/validate.py``.

Flies the expert with and without its final clearance check at ``--seed 5000`` (100
trials, 2 workers) in the six evaluation arenas, the training grammar and the four held-out
families into ``out/expert-clearance/``, copies each run's ``summary.json`` and
``config.json`` to ``validation/<run>/quadrotor_<arena>/`` here, and writes the rule's
verdict to ``decision.json``. A cell already copied is not flown again.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
ARENAS = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap", "grammar",
          "colonnade", "stairwell", "room", "undergrowth")
RUNS = {"expert": [], "expert-unchecked": ["--planner-option", "clearance_check_m=none"]}


def fly(run: str, arena: str) -> dict:
    target = HERE / "validation" / run / f"quadrotor_{arena}"
    if not (target / "summary.json").exists():
        out = ROOT / "out" / "expert-clearance" / run / arena
        subprocess.run(["pilot", "evaluate", "--planner", "expert", *RUNS[run], "--arena", arena,
                        "--trials", "100", "--seed", "5000", "--workers", "2", "--no-progress",
                        "--overwrite", "--out", str(out)], cwd=ROOT, check=True)
        target.mkdir(parents=True, exist_ok=True)
        for name in ("summary.json", "config.json"):
            shutil.copy(out / name, target / name)
    return json.loads((target / "summary.json").read_text())


def main() -> None:
    cells = {arena: {run: fly(run, arena) for run in RUNS} for arena in ARENAS}
    success = {run: {a: cells[a][run]["outcomes"]["success"] for a in ARENAS} for run in RUNS}
    checked, unchecked = success["expert"], success["expert-unchecked"]
    checks = {"no_cell_falls": all(checked[a] >= unchecked[a] for a in ARENAS),
              "more_successes": sum(checked.values()) > sum(unchecked.values())}
    decision = {"seed": 5000, "trials": 100, "success": success, "checks": checks,
                "check_stays_default": all(checks.values())}
    (HERE / "decision.json").write_text(json.dumps(decision, indent=1) + "\n")
    print(json.dumps(decision, indent=1))


if __name__ == "__main__":
    main()
