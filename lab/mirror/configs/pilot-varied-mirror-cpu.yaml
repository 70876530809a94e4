# The shipped generalist fine-tuned with mirror augmentation (its Narrow Gap
# failures are one-sided, 19 of 21 at openings on its right, and flip when it flies
# mirrored: a learned bias; lab/narrow-gap/narrow_gap_sides.py). Warm-started from the shipped
# model, 2 epochs over the varied demonstrations and their mirror images (each epoch holds
# twice the windows), at the DAgger rounds' learning rate:
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied.zarr
#   pilot train --config lab/mirror/configs/pilot-varied-mirror-cpu.yaml
dataset: data/quadrotor-varied.zarr
init: lab/candidates/pilot-varied-r2/pilot-quadrotor-cpu.safetensors  # the pilot shipped then
out: runs/pilot-varied-mirror-cpu
preset: cpu
policy: {variant: pilot}
epochs: 2
batch_size: 64
window: 8
learning_rate: 0.00025
lr_schedule: cosine
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
threads: 1
mirror: true
