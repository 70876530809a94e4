# DAgger for the fixed-wing PILOT-S (its Dense timeouts are near misses of the goal
# sphere that the expert's demonstrations, which end at the goal, never label a recovery
# from): rounds flown by the student in the fixed-wing training arenas, the expert
# labelling every state it visits, from the shipped paper-protocol model.
#   pilot dagger --config lab/fixedwing-dagger/configs/dagger-pilot-s-fixedwing-cpu.yaml --workers 1
data: [data/fixedwing-dart.zarr]
init: runs/pilot-s-fixedwing-cpu/model.safetensors
train: lab/fixedwing-goal-radius/configs/pilot-s-fixedwing-cpu.yaml
out: runs/dagger-pilot-s-fixedwing-cpu
platform: fixedwing
arena: train
rounds: 3
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
select: last         # chosen before any round was flown in the evaluation arenas: the
                     # held-out SR of round 0 (95 % PILOT, 100 % PILOT-S in 20 scenes)
                     # cannot rank rounds
