#!/usr/bin/env bash
# The paper preset end to end, as one command (a GPU machine; it runs on a CPU too, slowly):
#   bash lab/paper-preset/train_paper_preset.sh [NPROC]
# NPROC > 1 trains data-parallel with torchrun (one rank per GPU). Resumable: rerun after a
# kill and the collection and the training continue where they stopped.
set -euo pipefail
cd "$(dirname "$0")/.."
nproc_per_node="${1:-1}"
pilot collect --platform quadrotor --arena train --episodes 400 --seed 0 \
    --workers "$(nproc)" --perturb 0.5 --out data/quadrotor-dart.zarr  # resumes itself
if [ "$nproc_per_node" -gt 1 ]; then
  python -m torch.distributed.run --standalone --nproc_per_node "$nproc_per_node" \
      -m pilot.cli train --config configs/pilot-paper-gpu.yaml --resume
else
  pilot train --config configs/pilot-paper-gpu.yaml --resume
fi
pilot export --checkpoint runs/pilot-paper-gpu/model.safetensors \
    --out runs/pilot-paper-gpu/model.onnx
for arena in sparse moderate dense tilted cube narrow_gap; do
  pilot evaluate --planner pilot-paper --checkpoint runs/pilot-paper-gpu/model.onnx \
      --arena "$arena" --trials 100 --seed 1000 --workers "$(nproc)" \
      --out "out/pilot-paper-gpu/quadrotor_$arena" --resume
done
