"""The uniform weight average of a run's checkpoints (a "soup"), exported for flight.

    python scripts/soup.py OUT.safetensors A.safetensors B.safetensors [...]

Writes ``OUT.safetensors`` (:func:`pilot.policy.checkpoint.average_checkpoints`) and
``OUT.onnx`` beside it, which ``pilot evaluate --planner pilot --checkpoint OUT.onnx``
flies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pilot.deploy.export import export_onnx
from pilot.policy.checkpoint import average_checkpoints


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
