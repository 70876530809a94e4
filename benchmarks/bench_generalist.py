"""The wall time of each stage that makes a shipped model from nothing, by default the
generalist, ``pilot make pilot`` (target: collection, training and DAgger together within 2
hours of a 2-core machine).

``python benchmarks/bench_generalist.py [--model NAME] [--root DIR]`` runs ``pilot make NAME
--out DIR --no-progress`` (default ``make/NAME`` in the repository) under
``/usr/bin/time -v``, with its output in ``DIR.log``, and writes
``benchmarks/results/bench_generalist.json`` (``bench_make-NAME.json`` for another model): each
stage's wall time as the make's provenance (``DIR/pilot-quadrotor-cpu.json``) records it,
the whole run's wall time and peak memory, and whether the made files are the shipped ones
(the checkpoint's sha256 and its content, header and tensors; the ONNX graph's bytes with
the metadata entry that names the checkpoint file left out, since the shipped export names
the path it was exported from).
``--record`` writes the JSON from a make that was run by hand into ``--root`` (a make that
was interrupted and resumed sums its stages' times; the whole run's time is then absent).
It takes over an hour: not part of any test.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import subprocess
import time
from pathlib import Path

from common import machine, write_result
from pilot.models import shipped_files

ROOT = Path(__file__).resolve().parents[1]
COMMAND = "pilot make {model} --no-progress --out {root}"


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


def graph_sha256(path: Path) -> str:
    """The ONNX file's sha256 without its ``checkpoint`` metadata entry (a path) and with
    the removed experiments' fields at their neutral values left out of its policy config
    (the shipped generalist's export records them; ``pilot.policy.config.RETIRED``)."""
    import onnx

    from pilot.policy.config import RETIRED

    graph = onnx.load(str(path), load_external_data=False)
    kept = [p for p in graph.metadata_props if p.key != "checkpoint"]
    for entry in kept:
        if entry.key == "policy_config":
            config = json.loads(entry.value)
            for name, neutral in RETIRED["policy"].items():
                if config.get(name, neutral) == neutral:
                    config.pop(name, None)
            entry.value = json.dumps(config, sort_keys=True)
    del graph.metadata_props[:]
    graph.metadata_props.extend(kept)
    return hashlib.sha256(graph.SerializeToString()).hexdigest()


def safetensors_content(path: Path) -> tuple[dict, bytes]:
    """A checkpoint's header (as JSON data) and its tensor bytes: what two files share when
    they hold the same tensors and metadata (safetensors writes the metadata entries in
    hash order, which differs between processes, so equal checkpoints may differ in bytes)."""
    data = path.read_bytes()
    size = int.from_bytes(data[:8], "little")
    return json.loads(data[8:8 + size]), data[8 + size:]


def compare(made: dict[str, Path], shipped: dict[str, Path]) -> dict:
    sha = lambda p: hashlib.sha256(p.read_bytes()).hexdigest()  # noqa: E731
    return {"safetensors_sha256": sha(made["safetensors"]),
            "safetensors_equal_shipped": sha(made["safetensors"]) == sha(shipped["safetensors"]),
            "safetensors_content_equal_shipped": safetensors_content(made["safetensors"])
            == safetensors_content(shipped["safetensors"]),
            "tensors_equal_shipped": safetensors_content(made["safetensors"])[1]
            == safetensors_content(shipped["safetensors"])[1],
            "onnx_sha256": sha(made["onnx"]),
            "onnx_equal_shipped": sha(made["onnx"]) == sha(shipped["onnx"]),
            "onnx_graph_equal_shipped": graph_sha256(made["onnx"]) == graph_sha256(
                shipped["onnx"])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", default="pilot", help="a recipe's name (pilot make --list)")
    parser.add_argument("--root", help="the make's root (a fresh directory; default "
                        "make/MODEL)")
    parser.add_argument("--record", action="store_true",
                        help="read a finished make in --root instead of running it")
    parser.add_argument("--note", default="", help="how the make was run")
    parser.add_argument("--out", help="default benchmarks/results/bench_generalist.json "
                        "(pilot) or bench_make-MODEL.json")
    args = parser.parse_args()
    root = Path(args.root) if args.root is not None else ROOT / "make" / args.model
    name = "bench_generalist" if args.model == "pilot" else f"bench_make-{args.model}"
    out = args.out if args.out is not None else ROOT / "benchmarks" / "results" / f"{name}.json"
    command = COMMAND.format(model=args.model, root=root)
    run = None
    if not args.record:
        report = root.with_suffix(".time")
        root.parent.mkdir(parents=True, exist_ok=True)
        with open(root.with_suffix(".log"), "w") as log:
            subprocess.run(["/usr/bin/time", "-v", "-o", str(report), *command.split()],
                           cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, check=True)
        run = parse_time(report)
    from pilot.rollout.recipe import load_recipe

    recipe = load_recipe(args.model)
    shipped = shipped_files(recipe.planner, recipe.platform)
    made = {suffix: root / path.name for suffix, path in shipped.items()}
    provenance = json.loads(made["json"].read_text())
    write_result({"benchmark": name, "model": args.model, "machine": machine(),
                  "written_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                  "command": command, "note": args.note, "stages": provenance["stages"],
                  "total_wall_s": provenance["total_wall_s"], "run": run,
                  "made_vs_shipped": compare(made, shipped)}, out)


if __name__ == "__main__":
    main()
