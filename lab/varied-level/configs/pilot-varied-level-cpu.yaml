# An experiment (not shipped): lab/generalization/configs/pilot-varied-cpu.yaml on the varied scenes
# with start and goal at 1.5 m (arena varied-level, the same streams), so that the goal's
# relative height tells the student its altitude; the shipped generalist leaves Cube through
# the floor (z = 0.5 m) in 5 of its 8 failures.
#   pilot collect --platform quadrotor --arena varied-level --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied-level.zarr
#   pilot train --config lab/varied-level/configs/pilot-varied-level-cpu.yaml
dataset: data/quadrotor-varied-level.zarr
out: runs/pilot-varied-level-cpu
preset: cpu
policy: {variant: pilot}
epochs: 12
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
