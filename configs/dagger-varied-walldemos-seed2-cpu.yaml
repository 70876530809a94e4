# Issue 15, 2026-12-22 (third session): configs/dagger-varied-walldemos-seed0-cpu.yaml from
# training seed 2's round 0 (configs/pilot-varied-walldemos-seed2-cpu.yaml): the recipe's
# third DAgger run (seeds 0 and 1: round 2 flew the Narrow Gap at --seed 5000 to 87 / 77 %).
#   pilot dagger --config configs/dagger-varied-walldemos-seed2-cpu.yaml --workers 1
#   python scripts/soup.py runs/soup-walldemos-seed2/model.safetensors \
#       runs/pilot-varied-walldemos-seed2-cpu/model.safetensors \
#       runs/dagger-varied-walldemos-seed2-cpu/round-{1,2}/model.safetensors
# Declared 2026-12-22 before this run's students flew an evaluation arena: its round 2 is a
# candidate, flown in the Narrow Gap at --seed 5000 (100 trials, onnxruntime) first and in
# the other five arenas only if that reaches the ship rule's bar; the soup of rounds 0-2 is
# flown in the Narrow Gap for the record, not a candidate. The ship rule, unchanged: a
# student replaces the shipped pilot only if its Narrow Gap SR at --seed 5000 is >= 84 %
# and each other arena's >= the shipped student's minus 2 (the shipped student at
# --seed 5000: Sparse 99, Moderate 99, Dense 95, Tilted 96, Cube 87 %), and then flies the
# evaluation seeds (--seed 1000) for the tables.
data: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
init: runs/pilot-varied-walldemos-seed2-cpu/model.safetensors
train: configs/pilot-varied-walldemos-seed2-cpu.yaml
out: runs/dagger-varied-walldemos-seed2-cpu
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
