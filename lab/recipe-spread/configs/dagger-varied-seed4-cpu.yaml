# 2026-12-22: the shipped recipe's DAgger (lab/generalization/configs/dagger-varied-cpu.yaml, rounds
# 1-2 as shipped) from lab/recipe-spread/configs/pilot-varied-seed4-cpu.yaml (training seed 4), run beside
# the seed-5 one on the AMD EPYC VM: the recipe's fifth and sixth DAgger runs, a
# replication of the soup of stop 32 (training seeds 2 and 3) on two fresh runs.
#   pilot train --config lab/recipe-spread/configs/pilot-varied-seed4-cpu.yaml
#   pilot dagger --config lab/recipe-spread/configs/dagger-varied-seed4-cpu.yaml --workers 1
# Declared 2026-12-22 before this run's students flew an evaluation arena:
# - the soup (python lab/recipe-spread/soup.py, the uniform weight average of rounds 0, 1 and 2) is a
#   replicated lead if, in both the seed-4 and the seed-5 run, it flies the Narrow Gap at
#   --seed 5000 (100 trials, onnxruntime) at least as well as the same run's round 2 (the
#   rule of stop 32, which failed by 2 points in the seed-2 run); the soups' and round 2s'
#   Narrow Gap over the four runs at seeds 2-5 are reported whatever they are;
# - the ship rule, unchanged: a student (round 2 or soup) replaces the shipped pilot only
#   if its Narrow Gap SR at --seed 5000 is >= 84 % and each other arena's >= the shipped
#   student's minus 2 (Sparse 99, Moderate 99, Dense 95, Tilted 96, Cube 87).
data: [data/quadrotor-varied.zarr]
init: runs/pilot-varied-seed4-cpu/model.safetensors
train: lab/recipe-spread/configs/pilot-varied-seed4-cpu.yaml
out: runs/dagger-varied-seed4-cpu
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
