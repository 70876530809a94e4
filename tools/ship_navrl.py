"""Ship the NavRL-style policy: ``python tools/ship_navrl.py RUN [--stem STEM]``.

Copies ``RUN/best.safetensors`` (the best held-out success rate of ``pilot train-rl``) to
``src/pilot/models/STEM.safetensors``, exports ``STEM.onnx`` (the deterministic actor,
:func:`pilot.baselines.navrl.network.export_onnx`) and writes ``STEM.json``: the sha256,
the command and settings of the run (its ``config.json``), the evaluation it was kept at,
the learning curve (``history.jsonl``) and the machine; draws that curve into
``docs/navrl-learning-curve.png``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
from pathlib import Path

from pilot.baselines.navrl.network import export_onnx, load_network
from pilot.deploy.share import share_weights
from pilot.models import DIRECTORY as MODELS
from pilot.rollout.ship import machine

ROOT = Path(__file__).resolve().parents[1]


def cpu() -> str:
    """The CPU's model name."""
    return machine().split("-core ", 1)[1]


def training_scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    """SB3's per-iteration training return and success rate from the run's TensorBoard."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    found: dict[str, list[tuple[int, float]]] = {}
    for events in sorted((run / "tb").glob("*/events.out.tfevents.*")):
        accumulator = EventAccumulator(str(events))
        accumulator.Reload()
        for tag in ("rollout/ep_rew_mean", "rollout/success_rate"):
            if tag in accumulator.Tags()["scalars"]:
                found.setdefault(tag, []).extend((e.step, e.value)
                                                 for e in accumulator.Scalars(tag))
    return found


def plot_curve(history: list[dict], scalars: dict, out: Path) -> None:
    """Held-out and training success rates, and the training return, against env steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, sr_ax = plt.subplots(figsize=(6.4, 3.4))
    train_sr = scalars.get("rollout/success_rate", [])
    sr_ax.plot([s / 1e6 for s, _ in train_sr], [100 * v for _, v in train_sr], color="C0",
               alpha=0.5, lw=1, label="training scenes (last 100 episodes)")
    sr_ax.plot([h["steps"] / 1e6 for h in history], [100 * h["success_rate"] for h in history],
               "o-", color="C0", label="20 held-out scenes, Beta mean")
    sr_ax.set_xlabel("env steps (millions, 10 Hz decisions)")
    sr_ax.set_ylabel("success rate (%)", color="C0")
    sr_ax.set_ylim(-2, 102)
    sr_ax.legend(loc="upper left", fontsize=7)
    ret_ax = sr_ax.twinx()
    ret = scalars.get("rollout/ep_rew_mean", [])
    ret_ax.plot([s / 1e6 for s, _ in ret], [v for _, v in ret], color="C1", lw=1)
    ret_ax.set_ylabel("training return (per episode)", color="C1")
    wall = history[-1]["wall_s"] / 60
    sr_ax.set_title(f"NavRL-style PPO in the varied training scenes: {wall:.0f} min on 2 "
                    f"cores", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="the training run directory (runs/…)")
    parser.add_argument("--stem", default="navrl-quadrotor-cpu")
    parser.add_argument("--beside", default="nothing else", help="what ran beside it")
    parser.add_argument("--note", default="", help="how the run went, if not as commanded")
    args = parser.parse_args()
    run = ROOT / args.run
    config = json.loads((run / "config.json").read_text())
    history = [json.loads(line) for line in (run / "history.jsonl").open()]
    best = max(history, key=lambda h: (h["success_rate"], h["return"]))
    model, onnx = MODELS / f"{args.stem}.safetensors", MODELS / f"{args.stem}.onnx"
    shutil.copyfile(run / "best.safetensors", model)
    export_onnx(load_network(model), onnx)
    share_weights(onnx)
    flags = (f"--steps {config['total_steps']} --envs {config['envs']} --seed "
             f"{config['seed']} --eval-every {config['eval_every_steps']} --eval-episodes "
             f"{config['eval_episodes']}")
    provenance = {
        "model": model.name, "onnx": onnx.name,
        "sha256": hashlib.sha256(model.read_bytes()).hexdigest(),
        "planner": "navrl", "preset": "cpu",
        "protocol": "NavRL-style PPO (Stable-Baselines3, Beta policy) on exact ray casts in "
                    "the varied training scenes; best held-out success rate kept",
        "commands": ["pilot make navrl"],
        "recipe": "src/pilot/configs/models/navrl.yaml",
        "made_with": [f"pilot train-rl --out {args.run} {flags}",
                      f"python tools/ship_navrl.py {args.run}",
                      f"(in it) python -m pilot.deploy.share src/pilot/models/{onnx.name}"],
        "training": {**config, "wall_s": history[-1]["wall_s"],
                     "steps_per_s": round(history[-1]["steps"] / history[-1]["wall_s"], 1)},
        "kept": best,
        **({"note": args.note} if args.note else {}),
        "history": history,
        "machine": f"2-core {cpu()} (shared VM; {args.beside} ran beside it)",
    }
    (MODELS / f"{args.stem}.json").write_text(json.dumps(provenance, indent=1) + "\n")
    last = history[-1]["steps"]  # a run stopped after its last evaluation logs a little more
    scalars = {tag: [(step, v) for step, v in rows if step <= last]
               for tag, rows in training_scalars(run).items()}
    plot_curve(history, scalars, ROOT / "docs" / "navrl-learning-curve.png")
    print(f"shipped {args.stem} (steps {best['steps']}, held-out SR {best['success_rate']}): "
          f"{model.stat().st_size / 1e6:.2f} MB safetensors, {onnx.stat().st_size / 1e6:.2f} "
          f"MB onnx")


if __name__ == "__main__":
    main()
