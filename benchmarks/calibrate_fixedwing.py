"""How the fixed-wing arenas were calibrated: the expert's TL and D2NO against the paper's.

Flies the fixed-wing MPC expert (default options) through candidate cylinder arenas — each a
(density, radius range) pair — on calibration seeds that no table uses (5000 + i, not the
evaluation seeds 1000–1099), and records SR, TL and D2NO over the successes beside the
paper's Table VI (Sparse 100.16 m / 3.10 m, Moderate 100.24 / 2.04, Dense 100.44 / 1.68).
Our trial ends on entering the 3 m goal sphere, so its straight-line TL is about 97 m; the
paper's excess over a straight 100 m (0.16 / 0.24 / 0.44 m) is compared with ours over the
straight line to the sphere (``tl_excess_m``).
The calibrated Sparse / Moderate / Dense (``pilot.world.arenas.ARENAS["fixedwing"]``) are
the candidates whose TL and D2NO land nearest the paper's; docs/arenas.md says which.

    python benchmarks/calibrate_fixedwing.py [--trials 20] [--workers 2]
        [--out benchmarks/results/calibrate_fixedwing.json]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from common import machine, write_result
from pilot.planners import make
from pilot.sim.episode import GOAL_TOLERANCE_M, run_episode
from pilot.world.arenas import ArenaSpec, build_arena, vertical_cylinder

PAPER = {"sparse": (100.16, 3.10), "moderate": (100.24, 2.04), "dense": (100.44, 1.68)}
#: (1 / density in m² per obstacle, radius range in m)
CANDIDATES = [(inverse, radius) for radius in ((1.0, 3.0), (0.5, 1.5))
              for inverse in (1000, 600, 400, 250)]
SEED0 = 5000
GOAL_RADIUS_M = GOAL_TOLERANCE_M["fixedwing"]


def trial(job: tuple[int, tuple[float, float], int]) -> tuple[bool, float, float, float]:
    """(success, TL (m), D2NO (m), TL − the straight line to the goal sphere (m))."""
    inverse, radius, seed = job
    spec = ArenaSpec(vertical_cylinder, (1 / inverse, 1 / inverse), radius)
    arena = build_arena("fixedwing", f"calibration-{inverse}-{radius}", seed, spec)
    log = run_episode(make("expert"), arena, seed, "fixedwing")
    straight_m = np.linalg.norm(arena.goal - arena.start) - GOAL_RADIUS_M
    return log.success, log.path_length_m, log.min_clearance_m, log.path_length_m - straight_m


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="benchmarks/results/calibrate_fixedwing.json")
    args = parser.parse_args()
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for inverse, radius in CANDIDATES:
            jobs = [(inverse, radius, SEED0 + i) for i in range(args.trials)]
            results = list(pool.map(trial, jobs))
            ok = [r for r in results if r[0]]
            row = {"density_per_m2": f"1/{inverse}", "radius_m": list(radius),
                   "sr_pct": 100 * len(ok) / len(results),
                   "tl_m": float(np.mean([r[1] for r in ok])) if ok else None,
                   "d2no_m": float(np.mean([r[2] for r in ok])) if ok else None,
                   "tl_excess_m": float(np.mean([r[3] for r in ok])) if ok else None}
            rows.append(row)
            print(row, flush=True)
    write_result({"benchmark": "calibrate_fixedwing", "machine": machine(),
                  "trials": args.trials, "seeds": f"{SEED0}-{SEED0 + args.trials - 1}",
                  "paper": PAPER, "candidates": rows}, args.out)


if __name__ == "__main__":
    main()
