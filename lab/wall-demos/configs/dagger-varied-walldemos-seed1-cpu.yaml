# 2026-12-22: lab/wall-demos/configs/dagger-varied-walldemos-seed0-cpu.yaml from training seed 1's
# round 0 (lab/wall-demos/configs/pilot-varied-walldemos-seed1-cpu.yaml, Narrow Gap 54 % at --seed 5000):
# the replication the seed-0 run needs, whose round 2 flew the Narrow Gap at --seed 5000 to
# 87 % (lab/wall-demos/README.md).
#   pilot train --config lab/wall-demos/configs/pilot-varied-walldemos-seed1-cpu.yaml
#   pilot dagger --config lab/wall-demos/configs/dagger-varied-walldemos-seed1-cpu.yaml --workers 1
#   python lab/recipe-spread/soup.py runs/soup-walldemos-seed1/model.safetensors \
#       runs/pilot-varied-walldemos-seed1-cpu/model.safetensors \
#       runs/dagger-varied-walldemos-seed1-cpu/round-{1,2}/model.safetensors
# Declared 2026-12-22 before this run's students flew an evaluation arena: the seed-0 result
# replicates if this run's round 2 also flies the Narrow Gap at --seed 5000 (100 trials,
# onnxruntime) at >= 84 %, the ship rule's bar; its soup is flown and reported too. A
# student of this run is judged for shipping by the same ship rule as the seed-0 run's.
data: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
init: runs/pilot-varied-walldemos-seed1-cpu/model.safetensors
train: lab/wall-demos/configs/pilot-varied-walldemos-seed1-cpu.yaml
out: runs/dagger-varied-walldemos-seed1-cpu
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
