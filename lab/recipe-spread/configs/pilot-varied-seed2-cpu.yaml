# 2026-12-21: lab/generalization/configs/pilot-varied-cpu.yaml (the generalist's first stage) with
# training seed 2 instead of 0 (the same store and steps), the init of
# lab/recipe-spread/configs/dagger-varied-seed2-cpu.yaml; its header holds what this run measures and the
# rule, declared before it flew.
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied.zarr
#   pilot train --config lab/recipe-spread/configs/pilot-varied-seed2-cpu.yaml
dataset: data/quadrotor-varied.zarr
out: runs/pilot-varied-seed2-cpu
preset: cpu
policy: {variant: pilot}
epochs: 12
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 2
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
