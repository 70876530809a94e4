# The fixed-wing student PILOT (k = 10, TCN), CPU preset, trained as the quadrotor's paper-protocol
# student (configs/pilot-cpu.yaml) on the fixed-wing expert's demonstrations in its
# training arenas (train: 1/400 to 1/250 cylinders per m², between Moderate and Dense),
# with DART noise scaled to the aircraft (1.5 m/s, ~15 % of its 10 m/s cruise; the
# quadrotor's 0.5 m/s is ~20 % of its 2.5 m/s):
#   pilot collect --platform fixedwing --arena train --episodes 400 --seed 0 --workers 2 \
#       --perturb 1.5 --out data/fixedwing-dart.zarr
#   pilot train --config lab/fixedwing-goal-radius/configs/pilot-fixedwing-cpu.yaml
dataset: data/fixedwing-dart.zarr
out: runs/pilot-fixedwing-cpu
preset: cpu
policy: {variant: pilot}
epochs: 12
batch_size: 64
window: 8
learning_rate: 0.0005
lr_schedule: cosine
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
threads: 1
