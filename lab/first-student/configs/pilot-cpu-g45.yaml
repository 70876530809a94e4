# Ablation: the shipped recipe with the goal feature saturated at 4.5 m (paper eq. 14: 1 m).
#
#   pilot collect --platform quadrotor --arena train --episodes 400 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-dart.zarr
#   pilot train --config lab/first-student/configs/pilot-cpu-g45.yaml
dataset: data/quadrotor-dart.zarr
out: runs/pilot-cpu-g45
preset: cpu
policy: {variant: pilot, goal_saturation_m: 4.5}  # paper eq. 14: 1 m (README)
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
