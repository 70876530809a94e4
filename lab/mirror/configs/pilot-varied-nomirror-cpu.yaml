# The control of lab/mirror/configs/pilot-varied-mirror-cpu.yaml: the same warm start, data, learning
# rate and number of steps (4 epochs over the windows, against 2 over the windows and their
# mirror images), without the mirror images.
#   pilot train --config lab/mirror/configs/pilot-varied-nomirror-cpu.yaml
dataset: data/quadrotor-varied.zarr
init: lab/candidates/pilot-varied-r2/pilot-quadrotor-cpu.safetensors  # the pilot shipped then
out: runs/pilot-varied-nomirror-cpu
preset: cpu
policy: {variant: pilot}
epochs: 4
batch_size: 64
window: 8
learning_rate: 0.00025
lr_schedule: cosine
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
threads: 1
mirror: false
