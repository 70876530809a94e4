"""The wall time of each stage that makes the shipped generalist (issue target: collection,
DAgger and training together within 2 hours of a 2-core machine).

``python benchmarks/bench_generalist.py`` runs the stages one after another, as a user
would, each under ``/usr/bin/time -v`` with its output in ``logs/<stage>.time``, and writes
their wall times (and peak memory) to ``benchmarks/results/bench_generalist.json``.
``--record`` writes the JSON from the ``logs/<stage>.time`` files that such runs left, for
stages that were run by hand with the same commands (the committed figures: see ``note``);
a stage run in parts (resumed, or a DAgger run extended by more rounds) adds
``logs/<stage>-2.time`` … and its wall times are summed.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import time
from pathlib import Path

from common import machine, write_result

ROOT = Path(__file__).resolve().parents[1]
STAGES = (
    ("collect", "pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 "
                "--workers 2 --perturb 0.5 --out data/quadrotor-varied.zarr --no-progress"),
    ("collect_walls", "pilot collect --platform quadrotor --arena varied-walls --episodes 500 "
                      "--seed 0 --workers 2 --perturb 0.5 --out data/quadrotor-varied-walls.zarr "
                      "--no-progress"),
    ("train", "pilot train --config configs/pilot-varied-walldemos-seed2-cpu.yaml --no-progress"),
    # the shipped student is round 1 of this run (docs/student.md)
    ("dagger", "pilot dagger --config configs/dagger-varied-walldemos-seed2-cpu.yaml --rounds 1 "
               "--workers 2 --no-progress"),
)


def parse_time(path: Path) -> dict:
    """Wall time (s) and peak RSS (MiB) from a ``/usr/bin/time -v`` report."""
    text = path.read_text()
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    status = re.search(r"Exit status: (\d+)", text)
    if wall is None or status is None or status.group(1) != "0":
        raise SystemExit(f"{path}: not the report of a finished, successful run")
    parts = [float(x) for x in wall.group(1).split(":")]
    seconds = sum(x * 60 ** i for i, x in enumerate(reversed(parts)))
    return {"wall_s": round(seconds, 1), "peak_rss_mib": round(int(rss.group(1)) / 1024)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--record", action="store_true",
                        help="read logs/<stage>.time instead of running the stages")
    parser.add_argument("--note", default="", help="how the stages were run")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" /
                                             "bench_generalist.json"))
    args = parser.parse_args()
    logs = ROOT / "logs"
    logs.mkdir(exist_ok=True)
    stages = []
    for name, command in STAGES:
        report = logs / f"{name}.time"
        if not args.record:
            with open(logs / f"{name}.out", "w") as out:
                subprocess.run(["/usr/bin/time", "-v", "-o", str(report), *command.split()],
                               cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, check=True)
        # a stage run in parts (interrupted and resumed, or extended): logs/<stage>-2.time …
        parts = [parse_time(p) for p in [report, *sorted(logs.glob(f"{name}-*.time"))]]
        stages.append({"stage": name, "command": command, "parts": len(parts),
                       "wall_s": round(sum(p["wall_s"] for p in parts), 1),
                       "peak_rss_mib": max(p["peak_rss_mib"] for p in parts)})
    write_result({"benchmark": "bench_generalist", "machine": machine(),
                  "written_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                  "note": args.note,
                  "stages": stages,
                  "total_wall_s": round(sum(s["wall_s"] for s in stages), 1)}, args.out)


if __name__ == "__main__":
    main()
