"""Ship a trained student: ``python results/ship.py RUN STEM --collect "pilot collect …"
--protocol "…" [--wall-s S] [--collect-wall-s S]``.

Copies ``RUN/model.safetensors`` to ``src/pilot/models/STEM.safetensors``, exports
``STEM.onnx`` from it (``pilot export``, then ``python -m pilot.deploy.share``: the export
reads its weights from the checkpoint, one copy of them) and writes ``STEM.json``: the
file's sha256, the variant and preset, the commands that made it (the collection given, then
``pilot train --config`` of the run's own config file), the dataset (episodes, steps, seeds, success
share, from the store itself), the training (epochs, seed, wall time, threads, the last
validation row) and the machine. ``pilot.models.SHIPPED`` names the stems the planners fly.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import platform
import shutil
import subprocess
from pathlib import Path

import numpy as np

from pilot.data.schema import OUTCOMES
from pilot.data.store import DemoStore
from pilot.deploy.share import share_weights

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "src" / "pilot" / "models"


def cpu() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def dataset_facts(path: str, seed: int) -> dict:
    store = DemoStore(ROOT / path)
    outcomes = store.read("episode_outcome")
    episodes = store.committed.episodes
    return {"path": path, "episodes": episodes, "steps": store.committed.steps,
            "seeds": f"{seed}-{seed + episodes - 1} (train arenas)",
            "success_share": round(float(np.mean(outcomes == OUTCOMES.index("success"))), 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="the training run directory (runs/…)")
    parser.add_argument("stem", help="the shipped files' stem (e.g. pilot-s-quadrotor-cpu)")
    parser.add_argument("--config", required=True, help="the training config it ran")
    parser.add_argument("--collect", required=True, help="the command that made its data")
    parser.add_argument("--collect-seed", type=int, default=0)
    parser.add_argument("--protocol", required=True)
    parser.add_argument("--wall-s", type=float, help="the training's wall time (s)")
    parser.add_argument("--collect-wall-s", type=float, help="the collection's wall time (s)")
    parser.add_argument("--beside", default="other training and collection jobs of ours",
                        help="what ran beside it on the machine")
    args = parser.parse_args()
    run = ROOT / args.run
    resolved = json.loads((run / "config.json").read_text())
    history = [json.loads(line) for line in (run / "history.jsonl").open()]
    model, onnx = MODELS / f"{args.stem}.safetensors", MODELS / f"{args.stem}.onnx"
    shutil.copy(run / "model.safetensors", model)
    subprocess.run(["pilot", "export", "--checkpoint", str(model), "--out", str(onnx)],
                   check=True, cwd=ROOT)
    share_weights(onnx)
    train, policy = resolved["train"], resolved["policy"]
    relative = lambda p: str(p.relative_to(ROOT))  # noqa: E731
    provenance = {
        "model": model.name, "onnx": onnx.name,
        "sha256": hashlib.sha256(model.read_bytes()).hexdigest(),
        "variant": policy["variant"], "preset": train["preset"], "protocol": args.protocol,
        "commands": [args.collect, f"pilot train --config {args.config}",
                     f"python results/ship.py {args.run} {args.stem} --config {args.config} …",
                     f"(cp {args.run}/model.safetensors {relative(model)}; pilot export "
                     f"--checkpoint {relative(model)} --out {relative(onnx)})",
                     f"python -m pilot.deploy.share {relative(onnx)}"],
        "dataset": {**dataset_facts(train["dataset"], args.collect_seed),
                    "collect_wall_s": args.collect_wall_s},
        "training": {"epochs": history[-1]["epoch"], "seed": train["seed"],
                     "wall_s": args.wall_s, "threads": train["threads"],
                     "final_validation": {k: v for k, v in history[-1].items()
                                          if k.startswith("val_")}},
        "machine": f"2-core {cpu()} (shared VM; {args.beside} ran beside it)",
    }
    (MODELS / f"{args.stem}.json").write_text(json.dumps(provenance, indent=1) + "\n")
    print(f"shipped {args.stem}: {model.stat().st_size / 1e6:.1f} MB safetensors, "
          f"{onnx.stat().st_size / 1e6:.1f} MB onnx")


if __name__ == "__main__":
    main()
