"""The grammar student's validation runs and its shipping rule (README.md): ``python
lab/grammar-student/validate.py``.

Flies the candidates — rounds 1 and 2 of ``pilot make lab/grammar-student/recipe.yaml --out
make/pilot-grammar`` — as ``--planner pilot --checkpoint …`` (so with the planner's
defaults, the depth guard on) at ``--seed 5000`` (100 trials, 2 workers) in the six
evaluation arenas and the four held-out families into ``out/grammar-student/``, and copies
each run's ``summary.json`` and ``config.json`` to ``validation/<run>/quadrotor_<arena>/``
here. The shipped ``pilot`` flown the same way is ``lab/depth-guard/validation/pilot-guard``
(the same planner, options and seeds; its Dense cell is flown again here, ``pilot-check``,
to show that it replays). The rule's verdict goes to ``decision.json``. A cell already
copied is not flown again.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
ROUNDS = ROOT / "make" / "pilot-grammar" / "runs" / "dagger-grammar-cpu"
SHIPPED = ROOT / "lab" / "depth-guard" / "validation" / "pilot-guard"
ARENAS = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap")
HELD_OUT = ("colonnade", "stairwell", "room", "undergrowth")
RUNS = {"round-1": ["--checkpoint", str(ROUNDS / "round-1" / "model.onnx")],
        "round-2": ["--checkpoint", str(ROUNDS / "round-2" / "model.onnx")],
        "pilot-check": []}
MAX_ARENA_LOSS, MAX_HELD_OUT_LOSS, MAX_OVER_ACCEL_PCT = 2, 5, 1.0


def fly(run: str, arena: str, seed: int = 5000) -> dict:
    target = HERE / "validation" / run / f"quadrotor_{arena}"
    if not (target / "summary.json").exists():
        out = ROOT / "out" / "grammar-student" / run / arena
        subprocess.run(["pilot", "evaluate", "--planner", "pilot", *RUNS[run], "--arena", arena,
                        "--trials", "100", "--seed", str(seed), "--workers", "2",
                        "--no-progress", "--overwrite", "--out", str(out)], cwd=ROOT,
                       check=True)
        target.mkdir(parents=True, exist_ok=True)
        for name in ("summary.json", "config.json"):
            shutil.copy(out / name, target / name)
    return json.loads((target / "summary.json").read_text())


def verdict(candidate: dict, shipped: dict) -> dict:
    success = {a: candidate[a]["outcomes"]["success"] for a in candidate}
    base = {a: shipped[a]["outcomes"]["success"] for a in shipped}
    losses = {a: base[a] - success[a] for a in candidate}
    checks = {
        "more_successes": sum(success.values()) > sum(base.values()),
        "no_arena_loses_more_than_2": max(losses[a] for a in ARENAS) <= MAX_ARENA_LOSS,
        "no_held_out_family_loses_more_than_5":
            max(losses[a] for a in HELD_OUT) <= MAX_HELD_OUT_LOSS,
        "over_acceleration_at_most_1_pct":
            max(candidate[a]["over_accel_pct"] for a in candidate) <= MAX_OVER_ACCEL_PCT}
    return {"success": success, "total": sum(success.values()), "losses": losses,
            "checks": checks, "passes": all(checks.values())}


def main() -> None:
    cells = ARENAS + HELD_OUT
    shipped = {a: json.loads((SHIPPED / f"quadrotor_{a}" / "summary.json").read_text())
               for a in cells}
    replay = fly("pilot-check", "dense")
    replays = replay["outcomes"] == shipped["dense"]["outcomes"] and \
        replay["d2no"] == shipped["dense"]["d2no"]
    rounds = {run: verdict({a: fly(run, a) for a in cells}, shipped)
              for run in ("round-1", "round-2")}
    passing = [r for r in rounds if rounds[r]["passes"]]
    decision = {"seed": 5000, "trials": 100,
                "shipped_success": {a: shipped[a]["outcomes"]["success"] for a in cells},
                "shipped_total": sum(shipped[a]["outcomes"]["success"] for a in cells),
                "shipped_replays_in_dense": replays, "candidates": rounds,
                "best_passing": max(passing, key=lambda r: rounds[r]["total"])
                if passing else None}
    (HERE / "decision.json").write_text(json.dumps(decision, indent=1) + "\n")
    print(json.dumps(decision, indent=1))


if __name__ == "__main__":
    main()
