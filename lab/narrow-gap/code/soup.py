"""The weight average ("soup") of checkpoints, removed from the package (README here).

    python lab/narrow-gap/code/soup.py OUT.safetensors A.safetensors B.safetensors [...]

Writes ``OUT.safetensors`` and ``OUT.onnx`` beside it, which ``pilot evaluate --planner
pilot --checkpoint OUT.onnx`` flies (lab/recipe-spread: the soup of rounds 0-2).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pilot.deploy.export import export_onnx
from pilot.errors import CheckpointError
from pilot.policy.checkpoint import load_checkpoint, save_checkpoint


def average_checkpoints(paths: list[str | Path], out: str | Path) -> Path:
    """Write the uniform average of the checkpoints ``paths`` (a weight "soup", Wortsman et
    al. 2022) to ``out``: every floating-point tensor (weights, BatchNorm statistics, target
    statistics) is the mean over the checkpoints; integer ones (BatchNorm step counters)
    are the first's. Meant for fine-tunes of one run (DAgger rounds), whose weights can be
    expected in one basin (not checked); the checkpoints must share one policy config
    (:class:`CheckpointError` names the first that differs)."""
    import torch

    if not paths:
        raise CheckpointError("average_checkpoints: no checkpoints given")
    models = [load_checkpoint(path)[0] for path in paths]
    first = models[0].config.to_dict()
    for path, model in zip(paths[1:], models[1:], strict=True):
        if model.config.to_dict() != first:
            raise CheckpointError(f"{path}: its policy config differs from {paths[0]}'s; "
                                  f"only checkpoints of one config can be averaged")
    states = [model.state_dict() for model in models]
    average = {name: (torch.stack([state[name] for state in states]).mean(0)
                      if tensor.is_floating_point() else tensor)
               for name, tensor in states[0].items()}
    models[0].load_state_dict(average)
    return save_checkpoint(models[0], out, {"average_of": [str(p) for p in paths]})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("checkpoints", type=Path, nargs="+")
    args = parser.parse_args()
    checkpoint = average_checkpoints(args.checkpoints, args.out)
    onnx = export_onnx(checkpoint, checkpoint.with_suffix(".onnx"))
    print(f"{checkpoint}: the average of {len(args.checkpoints)} checkpoints; {onnx}")


if __name__ == "__main__":
    main()
