# 2026-12-21: the shipped recipe's DAgger (lab/generalization/configs/dagger-varied-cpu.yaml, rounds
# 1-2 as shipped) from lab/recipe-spread/configs/pilot-varied-seed3-cpu.yaml (training seed 3), run beside
# the seed-2 one on the AMD EPYC VM: with the shipped run (Intel, 79 % in the Narrow
# Gap at --seed 5000 at round 2) and its re-run (AMD, 48 %), the recipe's third and fourth
# DAgger runs, measuring its spread.
#   pilot train --config lab/recipe-spread/configs/pilot-varied-seed3-cpu.yaml
#   pilot dagger --config lab/recipe-spread/configs/dagger-varied-seed3-cpu.yaml --workers 1
# Declared 2026-12-21 before this run's students flew an evaluation arena:
# - the spread: round 2's Narrow Gap SR at --seed 5000 (100 trials, onnxruntime) over the
#   four runs, reported whatever it is;
# - the soup: the uniform weight average of this run's rounds 0, 1 and 2 (rounds 1-2 are
#   fine-tunes of round 0; python lab/recipe-spread/soup.py) is a lead if, in both the seed-2 and the
#   seed-3 run, it flies that Narrow Gap at least as well as the same run's round 2;
# - the ship rule, unchanged: a student (round 2 or soup) replaces the shipped pilot only
#   if its Narrow Gap SR at --seed 5000 is >= 84 % and each other arena's >= the shipped
#   student's minus 2 (Sparse 99, Moderate 99, Dense 95, Tilted 96, Cube 87).
data: [data/quadrotor-varied.zarr]
init: runs/pilot-varied-seed3-cpu/model.safetensors
train: lab/recipe-spread/configs/pilot-varied-seed3-cpu.yaml
out: runs/dagger-varied-seed3-cpu
platform: quadrotor
arena: varied
rounds: 2
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
select: last         # declared above: round 2 is the candidate
