"""Shared by the benchmarks: the machine description and the JSON output."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numba
import numpy as np

from pilot.eval.paper import cpu_model


def machine() -> dict:
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "numba_threads": numba.get_num_threads(),
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__}


def median_ms(fn, repeats: int) -> float:
    """Median wall time (ms) of ``repeats`` calls of ``fn``, after one warm-up call (JIT,
    caches)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times) * 1e3)


def stats(seconds) -> dict:
    """Median and p95 (ms) and the count of per-step times given in seconds."""
    ms = 1e3 * np.asarray(seconds)
    return {"median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95)),
            "steps": len(ms)}


def write_result(result: dict, out: str | Path) -> None:
    """Write the benchmark's JSON to ``out`` and print it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(result, indent=1) + "\n"
    out.write_text(text)
    print(text, end="")
