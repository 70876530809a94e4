# 2026-12-22: the generalist's round 0 (lab/generalization/configs/pilot-varied-cpu.yaml) trained on
# twice the expert demonstrations: the 500 varied ones and 500 of varied-walls (the varied
# family with 2-3 walls in every scene; docs/arenas.md). The expert lines its path up with an
# opening early (its labels near a wall point at an opening the camera shows in 94 % of the
# demonstrations' steps, lab/wall-demos/README.md), so these are wall labels the student can imitate,
# unlike the DAgger rounds' at walls. Half the epochs (6) over twice the data: about the same
# gradient steps as the plain round 0s' 12. Training seed 0.
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied.zarr
#   pilot collect --platform quadrotor --arena varied-walls --episodes 500 --seed 0 \
#       --workers 2 --perturb 0.5 --out data/quadrotor-varied-walls.zarr
#   pilot train --config lab/wall-demos/configs/pilot-varied-walldemos-seed0-cpu.yaml
# Declared 2026-12-22 before this model flew an evaluation arena: more wall demonstrations
# are a lead (its DAgger runs and a second training seed come next) if this round 0 flies
# the Narrow Gap at --seed 5000 (100 trials, onnxruntime) above every plain round 0 of the
# recipe (training seeds 0-5: 54, 55, 64, 65, 72, 65 %); nothing is shipped from a round 0.
# The other five arenas at --seed 5000 are reported if it is a lead, not part of the rule.
dataset: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
out: runs/pilot-varied-walldemos-seed0-cpu
preset: cpu
policy: {variant: pilot}
epochs: 6
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
