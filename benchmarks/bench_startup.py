"""What the torch-free core buys: cold start of the main entry points, and the student's
planning step on each backend.

Cold start: each statement runs in a fresh interpreter (``--repeats`` times, the median
kept), with the wall time of the statement alone, how many ``pilot`` modules it loaded and
whether torch came with it. Step: the shipped student planning on the same recorded
observations on ``backend=onnx`` (the default) and ``backend=torch``, side by side in one
process, median µs per ``plan`` call.

    python benchmarks/bench_startup.py [--repeats 5] [--out benchmarks/results/bench_startup.json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np

from common import machine, write_result

STATEMENTS = {
    "import pilot.cli": "import pilot.cli",
    "make('pilot') (onnx)": "import pilot.planners as p; p.make('pilot')",
    "make('pilot', backend='torch')":
        "import pilot.planners as p; p.make('pilot', backend='torch')",
    "import pilot.deploy.runtime": "import pilot.deploy.runtime",
    "import pilot.policy.train": "import pilot.policy.train",
}


def cold(statement: str) -> dict:
    code = ("import sys, time, json\nbefore = set(sys.modules)\nt = time.perf_counter()\n"
            f"{statement}\nwall = time.perf_counter() - t\n"
            "new = set(sys.modules) - before\n"
            "print(json.dumps({'s': wall, 'pilot_modules': sum(m.startswith('pilot') for m in new),"
            " 'torch': 'torch' in new}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def step_times(steps: int) -> dict:
    """Median µs per plan of the shipped student, both backends on the same observations."""
    from pilot.planners import make
    from pilot.sim.episode import Episode
    from pilot.world import make_arena

    episode = Episode(make_arena("quadrotor", "dense", 1000), 1000)
    observation = episode.reset()
    planners = {b: make("pilot", backend=b) for b in ("onnx", "torch")}
    for planner in planners.values():
        planner.reset(episode.context())
    times = {b: [] for b in planners}
    for _ in range(steps):
        for backend, planner in planners.items():  # interleaved: the same machine state
            t = time.perf_counter()
            plan = planner.plan(observation)
            times[backend].append(time.perf_counter() - t)
        observation = episode.advance(plan)
        if observation is None:
            observation = episode.reset()
            for planner in planners.values():
                planner.reset(episode.context())
    med = {b: float(np.median(v) * 1e6) for b, v in times.items()}
    return {"plan_us_median": med, "torch_over_onnx": med["torch"] / med["onnx"],
            "steps": steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--out", default="benchmarks/results/bench_startup.json")
    args = parser.parse_args()
    startup = {}
    for name, statement in STATEMENTS.items():
        runs = [cold(statement) for _ in range(args.repeats)]
        startup[name] = {"s_median": float(np.median([r["s"] for r in runs])),
                         "pilot_modules": runs[0]["pilot_modules"], "torch": runs[0]["torch"]}
    write_result({"benchmark": "startup", "machine": machine(), "repeats": args.repeats,
                  "cold_start": startup, "student_step": step_times(args.steps)}, args.out)


if __name__ == "__main__":
    main()
