"""What a newcomer waits for: the README's two commands on a fresh clone, timed.

1. The main job: ``pip install .`` into a fresh venv (its wall time and the venv's size),
   then ``pilot demo`` there from an empty directory, twice: the first run compiles numba's
   kernels into its cache (cold), the second finds them (warm).
2. The tests: ``pip install -e '.[dev]'`` into another fresh venv (wall time, size), then
   plain ``pytest`` (the fast tier) in a fresh clone of the commit, then ``pytest -m slow``
   (the slow tier) unless ``--no-slow``.

Each venv is created without the system's packages, so pip fetches or reuses its cache as
a new user's would (the wall times include that). The README quotes these numbers.

    python benchmarks/bench_newcomer.py [--no-slow] [--out benchmarks/results/bench_newcomer.json]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import machine, write_result

ROOT = Path(__file__).resolve().parents[1]


def _timed(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> float:
    start = time.perf_counter()
    subprocess.run(args, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def _pytest(bin_: Path, clone: Path, env: dict[str, str], *args: str) -> dict:
    """One test tier: its wall time (s), exit status and pytest's closing line."""
    start = time.perf_counter()
    done = subprocess.run([str(bin_ / "pytest"), "-p", "no:cacheprovider", *args],
                          cwd=clone, env=env, capture_output=True, text=True)
    counts = [line for line in done.stdout.splitlines() if " passed" in line or " failed" in line]
    failed = [line for line in done.stdout.splitlines() if line.startswith("FAILED ")]
    return {"wall_s": time.perf_counter() - start, "exit": done.returncode,
            "summary": counts[-1].strip("= ") if counts else "", "failed": failed}


def _size_mb(path: Path) -> float:
    total = sum(p.stat().st_size for p in path.rglob("*") if p.is_file() and not p.is_symlink())
    return total / 1e6


def _venv(where: Path) -> tuple[Path, dict[str, str]]:
    subprocess.run([sys.executable, "-m", "venv", str(where)], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{where / 'bin'}{os.pathsep}{env['PATH']}"
    return where / "bin", env


def main_job(tmp: Path, clone: Path) -> dict:
    bin_, env = _venv(tmp / "core")
    install_s = _timed([str(bin_ / "pip"), "install", "-q", "."], clone, env)
    work = tmp / "empty"
    work.mkdir()
    demo = [str(bin_ / "pilot"), "demo", "--no-progress"]
    cold_s = _timed([*demo, "--out", "cold"], work, env)
    warm_s = _timed([*demo, "--out", "warm"], work, env)
    return {"command": "pip install . && pilot demo", "install_s": install_s,
            "venv_mb": _size_mb(tmp / "core"), "demo_cold_s": cold_s, "demo_warm_s": warm_s}


def tests(tmp: Path, clone: Path, slow: bool) -> dict:
    bin_, env = _venv(tmp / "dev")
    install_s = _timed([str(bin_ / "pip"), "install", "-q", "-e", ".[dev]"], clone, env)
    out = {"command": "pip install -e '.[dev]' && pytest", "install_s": install_s,
           "venv_mb": _size_mb(tmp / "dev"), "fast_tier": _pytest(bin_, clone, env)}
    if slow:
        out["slow_tier"] = _pytest(bin_, clone, env, "-m", "slow")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-slow", action="store_true", help="skip the slow tier")
    parser.add_argument("--note", default="", help="what else ran on the machine")
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/bench_newcomer.json"))
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.strip()
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        clone = tmp / "clone"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        result = {"benchmark": "newcomer", "machine": machine(), "commit": commit,
                  "load_average_at_start": os.getloadavg()[0], "note": args.note,
                  "main_job": main_job(tmp, clone), "tests": tests(tmp, clone, not args.no_slow)}
    write_result(result, args.out)


if __name__ == "__main__":
    main()
