# 2026-12-22: lab/wall-demos/configs/pilot-varied-walldemos-seed0-cpu.yaml (the round 0 on the
# varied and varied-walls demonstrations, 6 epochs) with training seed 1 instead of 0: the
# second training seed its declared rule asked for once seed 0 flew the Narrow Gap at
# --seed 5000 to 74 % (above every plain round 0: 54, 55, 64, 65, 72, 65 %).
#   pilot train --config lab/wall-demos/configs/pilot-varied-walldemos-seed1-cpu.yaml
# Declared 2026-12-22 before this model flew an evaluation arena: the lead replicates if this
# round 0 also flies the Narrow Gap at --seed 5000 (100 trials, onnxruntime) above every
# plain round 0 (> 72 %); nothing is shipped from a round 0.
dataset: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
out: runs/pilot-varied-walldemos-seed1-cpu
preset: cpu
policy: {variant: pilot}
epochs: 6
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 1
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
