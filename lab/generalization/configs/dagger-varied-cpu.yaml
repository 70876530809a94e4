# The shipped generalist: DAgger rounds on the varied training family, from the student of
# lab/generalization/configs/pilot-varied-cpu.yaml (lab/generalization/README.md, "Generalization").
#   pilot dagger --config lab/generalization/configs/dagger-varied-cpu.yaml --workers 2
data: [data/quadrotor-varied.zarr]
init: runs/pilot-varied-cpu/model.safetensors
train: lab/generalization/configs/pilot-varied-cpu.yaml
out: runs/dagger-varied-cpu
platform: quadrotor
arena: varied
rounds: 5            # planned 3, extended to 5 before round 3 ended (lab/generalization/README.md)
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
