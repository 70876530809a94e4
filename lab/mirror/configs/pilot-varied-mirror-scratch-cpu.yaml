# the shipped generalist's recipe from scratch (lab/generalization/configs/pilot-varied-cpu.yaml, then
# DAgger as lab/mirror/configs/dagger-varied-mirror-cpu.yaml) with one change: every training window is
# also given as its left-right mirror image (`mirror: true`), from the first epoch and in
# every DAgger round. The shipped student's Narrow Gap failures are one-sided (19 of 21 at
# openings on its right, lab/narrow-gap/narrow_gap_sides.py) and the bias flips when it flies
# mirrored; a fine-tune with mirror images did not remove it (lab/mirror/README.md, "Mirror
# augmentation"), which left this run, from scratch with DAgger, as the test.
# An epoch holds twice the windows, so 6 epochs make the 12 epochs' gradient steps.
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied.zarr
#   pilot train --config lab/mirror/configs/pilot-varied-mirror-scratch-cpu.yaml
# Ship rule: in the header of lab/mirror/configs/dagger-varied-mirror-cpu.yaml (its last round is the
# candidate; this round 0 is measured, not a candidate).
dataset: data/quadrotor-varied.zarr
out: runs/pilot-varied-mirror-scratch-cpu
preset: cpu
policy: {variant: pilot}
epochs: 6             # x2 windows (mirror): the 12 epochs' steps of lab/generalization/configs/pilot-varied-cpu.yaml
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
threads: 1
mirror: true
