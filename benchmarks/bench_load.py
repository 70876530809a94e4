"""In-process speed on a machine that is not idle: each path idle and beside other work.

Runs every measurement three times in this one run, under each load (started and stopped
here):

- ``idle``: nothing else of ours runs;
- ``busy``: one busy-looping Python process per spare core (``cores - 1``);
- ``numba``: one process running a parallel numba kernel back to back on all cores (another
  pilot process as every one ran before the thread setting: a second evaluation, the test
  suite; OpenMP's worker threads spin while they wait, and a parallel kernel beside them
  waits for a time slice at every join).

And two thread settings each:

- ``serial``: the default (``PILOT_KERNEL_THREADS`` unset: numba kernels on one thread);
- ``threads``: numba's parallel kernels on all cores, what every in-process path ran before
  the setting existed (``set_kernel_threads(cores)`` with the crossovers set to 0).

Measured:

1. *crossover*: the serial and parallel form of each batch kernel of
   :mod:`pilot.world.kernels` (signed distance, ray cast, depth render) over batch sizes on
   the quadrotor Dense arena; the crossover is the smallest size at which the parallel
   form's idle median is at least 10 % below the serial one (none: ``null``), the value the
   ``*_PARALLEL_MIN`` constants hold (used only where threads are allowed);
2. *paths*: the depth render at the student's 64×112, the expert's planning step and the
   shipped student's planning step (onnxruntime, then its limits projection) on the
   observations of one Dense flight (seed 1000, its first 60 steps), and ``pilot demo``
   (wall time of the command, a fresh process each). ``--rounds`` rounds, the two settings
   interleaved in each; medians over all of a setting's samples.

    python benchmarks/bench_load.py [--repeats 200] [--rounds 3]
        [--out benchmarks/results/bench_load.json]

Ratios: ``<setting>_<load>_over_idle`` per path (the target: ≤ 1.3 for the default), and
``serial_over_threads_idle`` (the default against the old behaviour, idle).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from common import machine, median_ms, write_result
from pilot import threads
from pilot.geometry.frames import look_at
from pilot.planners import make
from pilot.sensors import DepthCamera
from pilot.sim import Episode
from pilot.world import kernels, make_arena

SIZES = (64, 256, 512, 1024, 2048, 8192, 32768)  # points and rays
RESOLUTIONS = ((16, 28), (24, 42), (32, 56), (48, 80), (64, 112), (120, 212), (240, 424))
FLIGHT_STEPS = 60
CORES = len(os.sched_getaffinity(0))  # the cores this process may run on


#: the ``numba`` load: a parallel kernel back to back on numba's default threads
NUMBA_LOOP = """
import numpy as np
from pilot.world import kernels, make_arena
arena = make_arena("quadrotor", "dense", 0)
kinds, params, _, _ = arena.packed
points = np.random.default_rng(0).uniform(arena.bounds.lo, arena.bounds.hi, (4096, 3))
while True:
    kernels.sdf_parallel(points, kinds, params)
"""
LOADS = {"idle": [], "busy": [["-c", "while True: pass"]] * (CORES - 1),
         "numba": [["-c", NUMBA_LOOP]]}


@contextmanager
def load(name: str):
    """The processes of the load ``name`` for the duration of the block."""
    env = {k: v for k, v in os.environ.items() if k != threads.ENV}
    loops = [subprocess.Popen([sys.executable, *args], env=env) for args in LOADS[name]]
    time.sleep(3.0 if loops else 0.0)  # imports done, the scheduler sees them
    try:
        yield
    finally:
        for loop in loops:
            loop.kill()
            loop.wait()


@contextmanager
def setting(name: str):
    """The ``serial`` default or the old all-threads behaviour (see the module doc)."""
    saved = (kernels.SDF_PARALLEL_MIN, kernels.RAYS_PARALLEL_MIN, kernels.RENDER_PARALLEL_MIN)
    if name == "threads":
        threads.set_kernel_threads(CORES)
        kernels.SDF_PARALLEL_MIN = kernels.RAYS_PARALLEL_MIN = kernels.RENDER_PARALLEL_MIN = 0
    try:
        yield
    finally:
        threads.set_kernel_threads(None)
        kernels.SDF_PARALLEL_MIN, kernels.RAYS_PARALLEL_MIN, kernels.RENDER_PARALLEL_MIN = saved


def forms(serial, parallel_form, args: tuple, repeats: int) -> dict:
    """Median ms of a kernel's serial and parallel form on the same arguments."""
    return {"serial_ms": median_ms(lambda: serial(*args), repeats),
            "parallel_ms": median_ms(lambda: parallel_form(*args), repeats)}


def crossover(arena, repeats: int) -> dict:
    """Serial and parallel medians (ms) of each batch kernel over its sizes."""
    import numba

    numba.set_num_threads(CORES)
    rng = np.random.default_rng(0)
    kinds, params, lo, hi = arena.packed
    p = arena.start + 0.5 * (arena.goal - arena.start)
    rows = {"sdf": [], "raycast": [], "render": []}
    for n in SIZES:
        points = rng.uniform(arena.bounds.lo, arena.bounds.hi, (n, 3))
        dirs = rng.standard_normal((n, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        rays = (np.repeat(p[None], n, axis=0), dirs, 10.0, kinds, params, lo, hi)
        rows["sdf"].append({"size": n, **forms(kernels.sdf_serial, kernels.sdf_parallel,
                                               (points, kinds, params), repeats)})
        rows["raycast"].append({"size": n, **forms(kernels.raycast_serial,
                                                   kernels.raycast_parallel, rays, repeats)})
    r_wb = look_at(arena.goal - p)
    for height, width in RESOLUTIONS:
        camera = DepthCamera(height, width)
        origin, r_wo = camera.pose(p, r_wb)
        k = camera.intrinsics
        image = (origin, r_wo, camera._directions_o, camera.z_per_metre, kinds, params, lo, hi,
                 k.fx, k.fy, k.cx, k.cy, camera.min_range_m, camera.max_range_m)
        rows["render"].append({"size": height * width, "resolution": f"{height}x{width}",
                               **forms(kernels.render_depth_serial,
                                       kernels.render_depth_parallel, image, repeats)})
    return rows


def crossover_size(rows: list[dict]) -> int | None:
    for row in rows:
        if row["parallel_ms"] <= 0.9 * row["serial_ms"]:
            return row["size"]
    return None


def flight(arena, steps: int):
    """The expert's first ``steps`` planning steps on the arena: (observations, plan ms,
    the episode's context)."""
    episode = Episode(arena, 1000)
    observation = episode.reset()
    expert = make("expert")
    expert.reset(episode.context())
    observations, plan_ms = [], []
    while observation is not None and len(observations) < steps:
        observations.append(observation)
        start = time.perf_counter()
        plan = expert.plan(observation, arena)
        plan_ms.append(1e3 * (time.perf_counter() - start))
        observation = episode.advance(plan)
    return observations, plan_ms, episode.context()


def timed_ms(fn, calls: int) -> list[float]:
    """Wall ms of each of ``calls`` calls of ``fn``."""
    out = []
    for _ in range(calls):
        start = time.perf_counter()
        fn()
        out.append(1e3 * (time.perf_counter() - start))
    return out


def paths(arena, repeats: int, tmp: Path, tag: str) -> dict[str, list[float]]:
    """One round of samples: render and step times (ms), one ``pilot demo`` (s)."""
    camera = DepthCamera(64, 112)
    p = arena.start + 0.5 * (arena.goal - arena.start)
    r_wb = look_at(arena.goal - p)
    camera.render(arena, p, r_wb)  # warm
    render = timed_ms(lambda: camera.render(arena, p, r_wb), repeats)
    observations, plan_ms, context = flight(arena, FLIGHT_STEPS)
    student = make("pilot")  # the shipped model on onnxruntime, its limits projection on
    step_ms = []
    for _ in range(max(1, repeats // len(observations))):
        student.reset(context)
        for obs in observations:
            step_ms += timed_ms(lambda obs=obs: student.plan(obs), 1)
    env = dict(os.environ, PILOT_KERNEL_THREADS=str(CORES if tag == "threads" else 1))
    start = time.perf_counter()
    subprocess.run(["pilot", "demo", "--no-progress", "--overwrite", "--out",
                    str(tmp / f"demo-{tag}")], check=True, env=env, stdout=subprocess.DEVNULL)
    return {"render_64x112_ms": render, "expert_step_ms": plan_ms,
            "student_step_ms": step_ms, "demo_s": [time.perf_counter() - start]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", default="benchmarks/results/bench_load.json")
    args = parser.parse_args()
    arena = make_arena("quadrotor", "dense", 0)
    result: dict = {"benchmark": "load", "machine": machine(), "rounds": args.rounds,
                    "load_average_at_start": os.getloadavg()[0], "loads": {
                        name: [" ".join(a)[:40] for a in runs] for name, runs in LOADS.items()},
                    "crossover": {}, "paths": {"serial": {}, "threads": {}}}
    with tempfile.TemporaryDirectory() as tmp:
        for name in LOADS:
            with load(name):
                result["crossover"][name] = crossover(arena, args.repeats)
                samples: dict = {"serial": {}, "threads": {}}
                for _ in range(args.rounds):  # the settings interleaved: drift hits both
                    for tag in samples:
                        with setting(tag):
                            for key, values in paths(arena, args.repeats, Path(tmp),
                                                     tag).items():
                                samples[tag].setdefault(key, []).extend(values)
                for tag, runs in samples.items():
                    result["paths"][tag][name] = {k: float(np.median(v))
                                                  for k, v in runs.items()}
    result["crossover_size"] = {kernel: crossover_size(rows)
                                for kernel, rows in result["crossover"]["idle"].items()}
    ratios = {}
    for tag, runs in result["paths"].items():
        for name in ("busy", "numba"):
            ratios[f"{tag}_{name}_over_idle"] = {k: runs[name][k] / runs["idle"][k]
                                                 for k in runs["idle"]}
    serial, old = result["paths"]["serial"]["idle"], result["paths"]["threads"]["idle"]
    ratios["serial_over_threads_idle"] = {k: serial[k] / old[k] for k in serial}
    result["ratios"] = ratios
    write_result(result, args.out)


if __name__ == "__main__":
    main()
