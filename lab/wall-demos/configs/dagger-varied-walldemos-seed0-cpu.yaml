# 2026-12-22: the shipped recipe's DAgger (lab/generalization/configs/dagger-varied-cpu.yaml: 2 rounds
# of 100 varied episodes, beta 0.5^r, 3 warm-started epochs a round) from the round 0 trained
# on the varied and varied-walls demonstrations (lab/wall-demos/configs/pilot-varied-walldemos-seed0-cpu.yaml,
# Narrow Gap 74 % at --seed 5000, a lead by the rule in its header), aggregating both
# demonstration stores and the DAgger episodes.
#   pilot train --config lab/wall-demos/configs/pilot-varied-walldemos-seed0-cpu.yaml
#   pilot dagger --config lab/wall-demos/configs/dagger-varied-walldemos-seed0-cpu.yaml --workers 1
#   python lab/recipe-spread/soup.py runs/dagger-varied-walldemos-seed0-cpu/soup.safetensors \
#       runs/pilot-varied-walldemos-seed0-cpu/model.safetensors \
#       runs/dagger-varied-walldemos-seed0-cpu/round-{1,2}/model.safetensors
# Declared 2026-12-22 before this run's students flew an evaluation arena: the candidates are
# round 2 and the soup of rounds 0-2 (the uniform weight average, lab/recipe-spread/soup.py); each
# flies the Narrow Gap at --seed 5000 (100 trials, onnxruntime) first, and the other five
# arenas only if its Narrow Gap reaches the ship rule's bar. The ship rule, unchanged: a
# student replaces the shipped pilot only if its Narrow Gap SR at --seed 5000 is >= 84 % and
# each other arena's >= the shipped student's minus 2 (the shipped student at --seed 5000:
# Sparse 99, Moderate 99, Dense 95, Tilted 96, Cube 87 %), and then flies the evaluation
# seeds (--seed 1000) for the tables.
data: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
init: runs/pilot-varied-walldemos-seed0-cpu/model.safetensors
train: lab/wall-demos/configs/pilot-varied-walldemos-seed0-cpu.yaml
out: runs/dagger-varied-walldemos-seed0-cpu
platform: quadrotor
arena: varied
rounds: 2
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
select: last         # declared above: round 2 and the soup are the candidates
