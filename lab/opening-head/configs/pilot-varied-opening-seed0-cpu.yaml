# 2026-12-22: the generalist's round 0 (lab/generalization/configs/pilot-varied-cpu.yaml; the same
# store, steps and seed 0) with an auxiliary opening head (PolicyConfig.opening_head): a
# linear head on each frame's encoder features F_t trained to give where the nearest wall's
# opening is in that frame (normalised image coordinates; pilot.rollout.openings), weight
# 0.2 (chosen so that at its likely final value, a few hundredths, it is below the imitation
# term's 0.016 rather than above it; not tuned). The shipped student sees the opening at the
# first wall that stops it and does not take it, and global pooling keeps only weakly where
# in the image a feature is (lab/opening-head/README.md): the head makes F_t carry the opening's place.
# The head is a training label only: the plan and the ONNX export do not use it.
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied.zarr
#   python lab/opening-head/opening_targets.py data/quadrotor-varied.zarr data/quadrotor-varied.openings.npy
#   pilot train --config lab/opening-head/configs/pilot-varied-opening-seed0-cpu.yaml
# Declared 2026-12-22 before this model flew an evaluation arena: the opening head is a lead
# (its DAgger runs and a second training seed come next) if this round 0 flies the Narrow
# Gap at --seed 5000 (100 trials, onnxruntime) above every plain round 0 of the recipe
# (training seeds 0-5: 54, 55, 64, 65, 72, 65 %); nothing is shipped from a round 0. The
# other five arenas at --seed 5000 are reported if it is a lead, not part of the rule.
dataset: data/quadrotor-varied.zarr
opening_targets: [data/quadrotor-varied.openings.npy]
out: runs/pilot-varied-opening-seed0-cpu
preset: cpu
policy: {variant: pilot, opening_head: true}
epochs: 12
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0, opening: 0.2}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
