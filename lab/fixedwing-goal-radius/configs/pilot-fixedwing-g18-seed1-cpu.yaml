# The shipped fixed-wing PILOT's recipe (configs/pilot-fixedwing-g18-cpu.yaml) with a second
# training seed (where the paper's ordering does not reproduce, a second seed says
# whether it is one seed's luck). Not shipped.
#   pilot train --config lab/fixedwing-goal-radius/configs/pilot-fixedwing-g18-seed1-cpu.yaml
dataset: data/fixedwing-dart.zarr
out: runs/pilot-fixedwing-g18-cpu-seed1
preset: cpu
policy: {variant: pilot, goal_saturation_m: 18.0}
epochs: 12
batch_size: 64
window: 8
learning_rate: 0.0005
lr_schedule: cosine
validation_fraction: 0.1
success_only: true
seed: 1
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
threads: 1
