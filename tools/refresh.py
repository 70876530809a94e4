"""Re-make committed result runs: ``python tools/refresh.py LABEL [ARENA ...]``.

Each LABEL below is one planner setting; each run is ``pilot evaluate`` with 100 trials at
``--seed 1000`` into ``out/<label>/<platform>_<arena>``, whose ``summary.json``,
``config.json`` and ``table.md`` are then copied to ``<where>/<label>/…`` and whose wall
time, start time and load average are recorded in ``<where>/machine.json`` (with the
commit the run was made from). ``<where>`` is ``results`` for the shipped planners' runs and
the experiment's ``lab/<name>/results`` for the others (:data:`LAB`). ``python
tools/tables.py`` then re-renders the docs and the lab's READMEs.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from pilot.eval.paper import cpu_model

ROOT = Path(__file__).resolve().parents[1]
QUADROTOR = ("sparse", "moderate", "dense", "tilted", "cube", "narrow_gap")
FIXEDWING = ("sparse", "moderate", "dense")
FIXEDWING_HARD = ("sparse-hard", "moderate-hard", "dense-hard")
SEVERAL = ("sparse", "moderate", "dense")  # Tables IV and V
HELDOUT = ("colonnade", "stairwell", "room", "undergrowth")  # pilot.world.heldout

#: label → (planner arguments, platform, arenas); a label ``X-fixedwing`` writes under X
RUNS: dict[str, tuple[list[str], str, tuple[str, ...]]] = {
    "expert": (["--planner", "expert"], "quadrotor", QUADROTOR),
    "expert-fixedwing": (["--planner", "expert"], "fixedwing", FIXEDWING + FIXEDWING_HARD),
    # the shipped fixed-wing PILOT's recipe with training seed 1 (not shipped)
    "pilot-g18-seed1-fixedwing": (["--planner", "pilot", "--checkpoint",
                                   "runs/pilot-fixedwing-g18-cpu-seed1/model.onnx"],
                                  "fixedwing", FIXEDWING),
    # the shipped fixed-wing PILOT-S's recipe with training seed 1 (not shipped)
    "pilot-s-g18-seed1-fixedwing": (["--planner", "pilot-s", "--checkpoint",
                                     "runs/pilot-s-fixedwing-g18-cpu-seed1/model.onnx"],
                                    "fixedwing", FIXEDWING),
    # the shipped fixed-wing students: goal feature at 18 m (configs/*-fixedwing-g18-cpu.yaml)
    "pilot-fixedwing": (["--planner", "pilot"], "fixedwing", FIXEDWING),
    "pilot-s-fixedwing": (["--planner", "pilot-s"], "fixedwing", FIXEDWING),
    # the fixed-wing DAgger rounds from the 1 m students
    # (lab/fixedwing-dagger/configs/dagger-pilot{,-s}-fixedwing-cpu.yaml)
    **{f"{v}-fwdagger-r{r}-fixedwing": (["--planner", v, "--checkpoint",
                                         f"runs/dagger-{v}-fixedwing-cpu/round-{r}/model.onnx"],
                                        "fixedwing", FIXEDWING)
       for v in ("pilot", "pilot-s") for r in (1, 2, 3)},
    # DAgger round 2 from the shipped 18 m PILOT (not shipped: its rule at --seed 5000 failed
    # by one Dense trial; lab/fixedwing-dagger/configs/dagger-pilot-fixedwing-g18-cpu.yaml)
    "pilot-g18-fwdagger-r2-fixedwing": (["--planner", "pilot", "--checkpoint",
                                         "runs/dagger-pilot-fixedwing-g18-cpu/round-2/model.onnx"],
                                        "fixedwing", FIXEDWING),
    # fine-tuned on late approaches
    # (lab/fixedwing-dagger/configs/pilot{,-s}-fixedwing-approach-cpu.yaml)
    **{f"{v}-approach-fixedwing": (["--planner", v, "--checkpoint",
                                    f"runs/{v}-fixedwing-approach-cpu/model.onnx"],
                                   "fixedwing", FIXEDWING) for v in ("pilot", "pilot-s")},
    # the first shipped fixed-wing students, goal feature saturated at 1 m (the rows under
    # pilot-g1 / pilot-s-g1 are the runs of the shipped files of before 2026-12-18 evening)
    **{f"{v}-g1-fixedwing": (["--planner", v, "--checkpoint",
                              f"runs/{v}-fixedwing-cpu/model.onnx"],
                             "fixedwing", FIXEDWING) for v in ("pilot", "pilot-s")},
    "pilot-s": (["--planner", "pilot-s"], "quadrotor", QUADROTOR),
    "pilot-a": (["--planner", "pilot-a"], "quadrotor", SEVERAL),
    "pilot-h5": (["--planner", "pilot-h5"], "quadrotor", SEVERAL),
    "pilot-h15": (["--planner", "pilot-h15"], "quadrotor", SEVERAL),
    "pilot": (["--planner", "pilot"], "quadrotor", (*QUADROTOR, "grammar", *HELDOUT)),
    # the shipped pilot before the depth guard became its default (lab/depth-guard)
    "pilot-noguard": (["--planner", "pilot", "--planner-option", "guard=false"], "quadrotor",
                      (*QUADROTOR, "grammar", *HELDOUT)),
    "pilot-geofence": (["--planner", "pilot", "--planner-option", "geofence=true",
                        "--planner-option", "guard=false"], "quadrotor", QUADROTOR),
    # the generalist shipped as pilot until 2026-12-22 (lab/candidates/pilot-varied-r2/)
    **{f"pilot-varied-r2{suffix}": (["--planner", "pilot", "--checkpoint",
                                     "lab/candidates/pilot-varied-r2/pilot-quadrotor-cpu.onnx",
                                     *options], "quadrotor", QUADROTOR)
       for suffix, options in (("", []), ("-geofence", ["--planner-option", "geofence=true"]))},
    # the shipped generalist's round 0 (configs/pilot-varied-walldemos-seed2-cpu.yaml)
    "pilot-walldemos-seed2-r0": (["--planner", "pilot", "--checkpoint",
                                  "runs/dagger-varied-walldemos-seed2-cpu/round-0.onnx"],
                                 "quadrotor", QUADROTOR),
    "pilot-paper": (["--planner", "pilot-paper"], "quadrotor", QUADROTOR),
    "pilot-paper-nolimits": (["--planner", "pilot-paper", "--planner-option", "limits=false"],
                             "quadrotor", ("dense",)),
    "pilot-paper-dagger": (["--planner", "pilot-paper", "--checkpoint",
                            "runs/dagger-paper-cpu/round-3/model.onnx"], "quadrotor", QUADROTOR),
    "pilot-varied": (["--planner", "pilot", "--checkpoint",
                      "runs/dagger-varied-cpu/round-0.onnx"], "quadrotor", QUADROTOR),
    # the varied-scenes student from the seen expert's demonstrations (not shipped)
    "pilot-varied-seen": (["--planner", "pilot", "--checkpoint",
                           "runs/pilot-varied-seen-cpu/model.onnx"], "quadrotor", QUADROTOR),
    "pilot-varied-level": (["--planner", "pilot", "--checkpoint",
                            "runs/pilot-varied-level-cpu/model.onnx"], "quadrotor", QUADROTOR),
    "pilot-dagger-r5": (["--planner", "pilot", "--checkpoint",
                         "runs/dagger-varied-cpu/round-5/model.onnx"], "quadrotor", QUADROTOR),
    "pilot-paper-seed1": (["--planner", "pilot-paper", "--checkpoint",
                           "runs/pilot-cpu-seed1/model.onnx"], "quadrotor", QUADROTOR),
    "pilot-paper-seed1-fixedwing": (["--planner", "pilot", "--checkpoint",
                                     "runs/pilot-fixedwing-cpu-seed1/model.onnx"],
                                    "fixedwing", FIXEDWING),
    "ego": (["--planner", "ego"], "quadrotor", QUADROTOR),
    "ego-inflate2": (["--planner", "ego", "--planner-option", "inflation_voxels=2"],
                     "quadrotor", QUADROTOR),
    "ego-strict": (["--planner", "ego", "--planner-option", "strict_limits=true"], "quadrotor",
                   QUADROTOR),
    "ego-radius25": (["--planner", "ego", "--vehicle-option", "radius_m=0.25"], "quadrotor",
                     QUADROTOR[:5]),
    "ego-pool200": (["--planner", "ego", "--planner-option", "astar_pool=200"], "quadrotor",
                    ("narrow_gap",)),
    "ego-cap200k": (["--planner", "ego", "--planner-option", "astar_max_expansions=200000"],
                    "quadrotor", ("narrow_gap",)),
    "navrl": (["--planner", "navrl"], "quadrotor", QUADROTOR),
    "navrl-inflate0": (["--planner", "navrl", "--planner-option", "inflation_voxels=0"],
                       "quadrotor", QUADROTOR),
    "navrl-inflate0-noshield": (["--planner", "navrl", "--planner-option", "inflation_voxels=0",
                                 "--planner-option", "shield=false"], "quadrotor", QUADROTOR),
    "straight": (["--planner", "straight"], "quadrotor", ("sparse",)),
}


#: the run directories of experiments (not shipped planners) → their lab folder's results
LAB: dict[str, str] = {
    **{d: "lab/generalization/results" for d in (
        "pilot-varied-r2", "pilot-walldemos-seed2-r0", "pilot-paper-dagger", "pilot-varied",
        "pilot-dagger-r5")},
    "pilot-varied-r2-geofence": "lab/geofence/results",
    "pilot-varied-seen": "lab/seen-expert/results",
    "pilot-varied-level": "lab/varied-level/results",
    "pilot-paper-seed1": "lab/paper-ablations/results",
    **{d: "lab/fixedwing-goal-radius/results" for d in (
        "pilot-g18-seed1", "pilot-s-g18-seed1", "pilot-g1", "pilot-s-g1")},
    **{d: "lab/fixedwing-dagger/results" for d in (
        *(f"{v}-fwdagger-r{r}" for v in ("pilot", "pilot-s") for r in (1, 2, 3)),
        "pilot-g18-fwdagger-r2", "pilot-approach", "pilot-s-approach")},
    **{d: "lab/ego-tuning/results" for d in (
        "ego-inflate2", "ego-strict", "ego-radius25", "ego-pool200", "ego-cap200k")},
    **{d: "lab/navrl-inflation/results" for d in ("navrl-inflate0", "navrl-inflate0-noshield")},
}


def refresh(label: str, arenas: tuple[str, ...], workers: int = 2) -> None:
    args, platform, default = RUNS[label]
    directory = label.removesuffix("-fixedwing")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.strip()
    for arena in arenas or default:
        out = ROOT / "out" / directory / f"{platform}_{arena}"
        load, started = os.getloadavg(), time.time()
        subprocess.run(["pilot", "evaluate", *args, "--platform", platform, "--arena", arena,
                        "--trials", "100", "--seed", "1000", "--workers", str(workers),
                        "--no-progress", "--overwrite", "--out", str(out)], cwd=ROOT,
                       check=True)
        wall = time.time() - started
        where = ROOT / LAB.get(directory, "results")
        target = where / directory / f"{platform}_{arena}"
        target.mkdir(parents=True, exist_ok=True)
        for name in ("summary.json", "config.json", "table.md"):
            shutil.copy(out / name, target / name)
        path = where / "machine.json"
        machine = json.loads(path.read_text())
        machine["runs"][f"{directory}/{platform}_{arena}"] = {
            "wall_s": round(wall, 1), "commit": commit, "cpu": cpu_model(),
            "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
            "load_average_at_start": [round(x, 2) for x in load]}
        path.write_text(json.dumps(machine, indent=1) + "\n")


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] not in RUNS:
        sys.exit(f"usage: python tools/refresh.py {{{','.join(RUNS)}}} [ARENA ...]")
    refresh(sys.argv[1], tuple(sys.argv[2:]))
