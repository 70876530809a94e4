# DAgger for the shipped fixed-wing PILOT (goal feature at 18 m). Its Dense
# failures at `--seed 1000` are near misses of the goal sphere after the route pushed it
# 6-9 m to the side; the expert's demonstrations, which end at the goal, never label a
# recovery from such states. The DAgger rounds of lab/fixedwing-dagger/configs/dagger-pilot-fixedwing-cpu.yaml
# were flown from the 1 m model, which could not see the goal's distance at all; these are
# the same rounds (recipe, scenes, seeds) from the 18 m model.
#   pilot collect --platform fixedwing --arena train --episodes 400 --seed 0 --workers 1 \
#       --perturb 1.5 --out data/fixedwing-dart.zarr
#   pilot dagger --config lab/fixedwing-dagger/configs/dagger-pilot-fixedwing-g18-cpu.yaml --workers 1
# Ship rule, written before any of its students flew an evaluation arena: the last round's
# student replaces the shipped fixed-wing `pilot` if, at `--seed 5000` (100 trials a cell),
# its SR is at least the shipped PILOT's in each of Sparse, Moderate and Dense.
data: [data/fixedwing-dart.zarr]
init: src/pilot/models/pilot-fixedwing-cpu.safetensors
train: configs/pilot-fixedwing-g18-cpu.yaml
out: runs/dagger-pilot-fixedwing-g18-cpu
platform: fixedwing
arena: train
rounds: 2
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
select: last         # declared above: the last round is the candidate
