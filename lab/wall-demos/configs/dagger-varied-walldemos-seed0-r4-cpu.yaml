# 2026-12-22 (third session): lab/wall-demos/configs/dagger-varied-walldemos-seed0-cpu.yaml
# extended by two more rounds in the same run (rounds 3 and 4: 100 varied episodes each,
# beta 0.125 and 0.0625, 3 warm-started epochs each; rounds 1-2 are kept, not rewritten).
# Its round 2 flew 96 / 98 / 97 / 98 / 96 / 87 % at --seed 5000 and failed the ship rule by
# one Sparse trial (lab/wall-demos/README.md); it stays failed.
#   pilot dagger --config lab/wall-demos/configs/dagger-varied-walldemos-seed0-r4-cpu.yaml --workers 1
# Declared 2026-12-22 before rounds 3 and 4 were flown or trained: the one candidate is
# round 4 (round 3 is not flown in an evaluation arena). It flies the Narrow Gap at
# --seed 5000 (100 trials, onnxruntime) first, and the other five arenas only if its Narrow
# Gap reaches the ship rule's bar. The ship rule, unchanged: a student replaces the shipped
# pilot only if its Narrow Gap SR at --seed 5000 is >= 84 % and each other arena's >= the
# shipped student's minus 2 (the shipped student at --seed 5000: Sparse 99, Moderate 99,
# Dense 95, Tilted 96, Cube 87 %), and then flies the evaluation seeds (--seed 1000) for the
# tables.
data: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
init: runs/pilot-varied-walldemos-seed0-cpu/model.safetensors
train: lab/wall-demos/configs/pilot-varied-walldemos-seed0-cpu.yaml
out: runs/dagger-varied-walldemos-seed0-cpu
platform: quadrotor
arena: varied
rounds: 4
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
select: last         # declared above: round 4 is the candidate
