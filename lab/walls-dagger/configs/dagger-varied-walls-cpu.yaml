# the shipped generalist stops at Narrow Gap walls (21 of its 23 failures at
# `--seed 5000` at a wall, 19 of them with the opening at y < 0) after 2 DAgger rounds in
# `varied`, where 45 % of the scenes have no wall. Two more DAgger rounds from the shipped
# model, flown in `varied-walls` (the varied family with 2 or 3 walls in every scene, its own
# stream), the same recipe as lab/generalization/configs/dagger-varied-cpu.yaml otherwise; round 0's data is
# the varied demonstrations the shipped model started from (re-collected).
#   pilot collect --platform quadrotor --arena varied --episodes 500 --seed 0 --workers 2 \
#       --perturb 0.5 --out data/quadrotor-varied.zarr
#   pilot dagger --config lab/walls-dagger/configs/dagger-varied-walls-cpu.yaml --workers 2
# Ship rule, written before any of its students flew an evaluation arena: the last round's
# student replaces the shipped `pilot` if, at `--seed 5000` (100 trials a cell, onnxruntime),
# its Narrow Gap SR is at least 5 points above the shipped student's and each other arena's
# at least the shipped student's minus 2 points.
data: [data/quadrotor-varied.zarr]
init: lab/candidates/pilot-varied-r2/pilot-quadrotor-cpu.safetensors  # the pilot shipped then
train: lab/generalization/configs/pilot-varied-cpu.yaml
out: runs/dagger-varied-walls-cpu
platform: quadrotor
arena: varied-walls
rounds: 2
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 200000         # episode i: scene and sensor noise of seed 200000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j (varied-walls)
select: last         # declared above: the last round is the candidate
