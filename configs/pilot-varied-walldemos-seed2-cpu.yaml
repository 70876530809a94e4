# Issue 15, 2026-12-22 (third session): configs/pilot-varied-walldemos-seed0-cpu.yaml (the
# round 0 on the varied and varied-walls demonstrations, 6 epochs) with training seed 2: the
# recipe's third training seed, for its spread (seeds 0 and 1: round 0 74 / 54 %, round 2
# 87 / 77 % in the Narrow Gap at --seed 5000; the plain recipe's six round 2s: 48-79 %).
#   pilot train --config configs/pilot-varied-walldemos-seed2-cpu.yaml
#   pilot dagger --config configs/dagger-varied-walldemos-seed2-cpu.yaml --workers 1
# Declared 2026-12-22 before this model flew an evaluation arena: its round 0 flies the
# Narrow Gap at --seed 5000 for the record only (no rule rests on it); the DAgger run from it
# follows whatever it flies (its rule is in that config's header).
dataset: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
out: runs/pilot-varied-walldemos-seed2-cpu
preset: cpu
policy: {variant: pilot}
epochs: 6
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 2
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
