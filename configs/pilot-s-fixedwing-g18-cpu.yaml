# The fixed-wing PILOT-S of configs/pilot-s-fixedwing-cpu.yaml (the same demonstrations, seed and
# recipe) with one change: the goal feature saturated at 18 m, not 1 m (issue 16). The
# feature is Δ / max(‖Δ‖, r) (paper eq. 14, r = 1 m for the quadrotor). The fixed-wing's
# goal sphere is 3 m, so with r = 1 m the feature is a unit vector on every step it flies:
# the network never sees how far the goal is, and its timeouts are near misses of that
# sphere. 18 m is the plan's reach at the aircraft's top speed (1.5 s × 12 m/s), the rule
# configs/pilot-cpu-g45.yaml used for the quadrotor (1.5 s × 3 m/s = 4.5 m).
#   pilot collect --platform fixedwing --arena train --episodes 400 --seed 0 --workers 1 \
#       --perturb 1.5 --out data/fixedwing-dart.zarr
#   pilot train --config configs/pilot-s-fixedwing-g18-cpu.yaml
dataset: data/fixedwing-dart.zarr
out: runs/pilot-s-fixedwing-g18-cpu
preset: cpu
policy: {variant: pilot-s, goal_saturation_m: 18.0}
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
