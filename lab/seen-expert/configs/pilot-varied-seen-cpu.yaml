# lab/generalization/configs/pilot-varied-cpu.yaml (the generalist's first stage) with one change:
# its demonstrations come from the expert that knows only what its camera has shown
# (`knowledge=seen`, pilot.expert.seen), in the same 500 scenes with the same DART noise.
# The privileged expert lines its approach up with an opening before the camera can show
# it (6 % of its steps 0.5-3 m before a wall have the opening out of view against
# 18-25 % of the students' own, lab/narrow-gap/wall_labels.py); this one cannot.
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 1 \
#       --perturb 0.5 --planner-option knowledge=seen --out data/quadrotor-varied-seen.zarr
#   pilot train --config lab/seen-expert/configs/pilot-varied-seen-cpu.yaml
# Ship rule, written before it flew: it replaces the shipped `pilot` if, at `--seed 5000`
# (100 trials a cell), its Narrow Gap SR is at least 5 points above the shipped student's
# (79 %) and each other arena's at least the shipped student's minus 2 points. Without
# DAgger rounds it is first of all the comparison with the privileged demonstrations'
# student (the "varied scenes" column of lab/seen-expert/README.md: 58 % in the Narrow Gap at
# `--seed 1000`).
dataset: data/quadrotor-varied-seen.zarr
out: runs/pilot-varied-seen-cpu
preset: cpu
policy: {variant: pilot}
epochs: 12
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
