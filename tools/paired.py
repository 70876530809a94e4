"""The shipped student against the expert, trial by trial, in the held-out families:
``python tools/paired.py`` (after ``tools/refresh.py expert`` and ``tools/refresh.py pilot``).

Reads the per-trial outcomes of the two runs of each family (``out/<planner>/quadrotor_<family>/
trials.jsonl``, which the committed summaries were made from) and writes
``results/heldout_paired.json``: per family, the trials the expert solves and, of those, the
ones the student solves too (the same seeds, the same scenes).
"""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FAMILIES = ("grammar", "colonnade", "stairwell", "room", "undergrowth")


def outcomes(planner: str, family: str) -> dict[int, str]:
    path = ROOT / "out" / planner / f"quadrotor_{family}" / "trials.jsonl"
    return {r["seed"]: r["outcome"] for r in map(json.loads, path.read_text().splitlines())}


def main() -> None:
    families = {}
    for family in FAMILIES:
        expert, pilot = outcomes("expert", family), outcomes("pilot", family)
        if expert.keys() != pilot.keys():
            raise SystemExit(f"{family}: the two runs flew different seeds")
        solved = [s for s, o in expert.items() if o == "success"]
        families[family] = {"trials": len(expert), "expert_solved": len(solved),
                            "pilot_solved_of_those": sum(pilot[s] == "success" for s in solved)}
    out = ROOT / "results" / "heldout_paired.json"
    out.write_text(json.dumps({"seed": 1000, "families": families}, indent=1) + "\n")
    print(out.read_text(), end="")


if __name__ == "__main__":
    main()
