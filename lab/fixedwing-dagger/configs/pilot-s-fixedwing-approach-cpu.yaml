# The fixed-wing PILOT-S fine-tuned on late approaches (its Dense timeouts are near
# misses of the goal sphere; the demonstrations hold few final approaches with the goal to
# the side): the shipped paper-protocol PILOT-S, warm-started, 3 epochs on its demonstrations
# plus the expert's in the train-approach arenas (the train arenas' obstacles, the start
# 20–70 m before the goal and up to 90° off its bearing), DART noise as before:
#   pilot collect --platform fixedwing --arena train-approach --episodes 200 --seed 0 \
#       --workers 2 --perturb 1.5 --out data/fixedwing-approach.zarr
#   pilot train --config lab/fixedwing-dagger/configs/pilot-s-fixedwing-approach-cpu.yaml
dataset: [data/fixedwing-dart.zarr, data/fixedwing-approach.zarr]
init: runs/pilot-s-fixedwing-cpu/model.safetensors
out: runs/pilot-s-fixedwing-approach-cpu
preset: cpu
policy: {variant: pilot-s}
epochs: 3
batch_size: 64
window: 8
learning_rate: 0.00025
lr_schedule: cosine
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
threads: 1
