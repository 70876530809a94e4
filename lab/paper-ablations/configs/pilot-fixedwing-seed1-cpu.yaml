# The second training seed of the fixed-wing PILOT: lab/fixedwing-goal-radius/configs/pilot-fixedwing-cpu.yaml with seed 1
# (not shipped; its rows in Table VI say whether the first seed's ordering holds).
#   pilot train --config lab/paper-ablations/configs/pilot-fixedwing-seed1-cpu.yaml
dataset: data/fixedwing-dart.zarr
out: runs/pilot-fixedwing-cpu-seed1
preset: cpu
policy: {variant: pilot}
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
