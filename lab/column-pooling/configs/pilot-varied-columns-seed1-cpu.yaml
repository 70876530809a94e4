# 2026-12-22: lab/generalization/configs/pilot-varied-cpu.yaml (the generalist's first stage, round 0)
# with the encoder's final pooling kept per column band (encoder_columns: 7, the CPU
# preset's last feature map width; PolicyConfig): F_t then says where across the image a
# feature is, which global average pooling mostly does not, and the Narrow Gap failures
# looked like a side prior rather than a reading of the opening (lab/column-pooling/README.md,
# symmetric inference). Training seed 1; the same store and steps as the plain round 0s.
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied.zarr
#   pilot train --config lab/column-pooling/configs/pilot-varied-columns-seed1-cpu.yaml
# Declared 2026-12-22 before this model flew an evaluation arena: the column pooling is a
# lead (its DAgger runs come next) if both its round 0s (training seeds 0 and 1) fly the
# Narrow Gap at --seed 5000 (100 trials, onnxruntime) above every plain round 0 of the
# recipe (training seeds 0-5: 54, 55, 64, 65 % and the seed-4 and seed-5 ones of
# lab/recipe-spread/configs/pilot-varied-seed{4,5}-cpu.yaml); nothing is shipped from a round 0. The other
# five arenas at --seed 5000 are reported, not part of the rule.
dataset: data/quadrotor-varied.zarr
out: runs/pilot-varied-columns-seed1-cpu
preset: cpu
policy: {variant: pilot, encoder_columns: 7}
epochs: 12
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 1
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
