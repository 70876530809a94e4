"""Where the slowest cells of ``pilot paper`` spend their time: one trial of each, profiled.

The full run's wall time per cell is in ``results/paper/cells.json``; the two rows that
dominate it are the paper's MPC (``obstacle_points=all``) and the EGO-style planner in the
Narrow Gap. This flies one trial of each under cProfile and reports the trial's wall time and
the share of it in the functions that dominate (OSQP's solve; the A* search, and the count
of its failed searches).

    python benchmarks/profile_paper_cells.py [--out benchmarks/results/profile_paper_cells.json]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from common import machine, write_result
from pilot.eval.montecarlo import EvaluateConfig, run_trial

CASES = {
    "mpc-all/quadrotor_dense": (EvaluateConfig(planner="expert", arena="dense", progress=False,
                                               planner_options={"obstacle_points": "all"}),
                                1000, ("osqp.ext_builtin.solve", "{built-in method osqp")),
    "ego/quadrotor_narrow_gap": (EvaluateConfig(planner="ego", arena="narrow_gap",
                                                progress=False), 1005, ("_astar",)),
}


def profile(config: EvaluateConfig, seed: int, needles: tuple[str, ...]) -> dict:
    run_trial(config, seed + 50, None)  # compile and warm the planner first
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    log = run_trial(config, seed, None)
    profiler.disable()
    wall = time.perf_counter() - start
    stats = pstats.Stats(profiler).stats
    hot = {}
    for (filename, line, name), (_, calls, tottime, _, _) in stats.items():
        label = f"{filename}:{line}({name})"
        if any(n in label for n in needles):
            hot[name] = {"calls": calls, "s": round(tottime, 3),
                         "share": round(tottime / wall, 3)}
    return {"seed": seed, "outcome": log.outcome, "plans": len(log.plan_index),
            "wall_s": round(wall, 2), "events": log.events, "hot": hot}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/profile_paper_cells.json")
    args = parser.parse_args()
    write_result({"benchmark": "profile_paper_cells", "machine": machine(),
                  "cases": {k: profile(*v) for k, v in CASES.items()}}, args.out)


if __name__ == "__main__":
    main()
