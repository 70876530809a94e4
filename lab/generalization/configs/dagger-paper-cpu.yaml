# The shipped generalist: DAgger rounds on the varied training family, from the student of
# configs/pilot-cpu.yaml (lab/generalization/README.md, "Generalization").
#   pilot dagger --config lab/generalization/configs/dagger-varied-cpu.yaml --workers 2
data: [data/quadrotor-dart.zarr]
init: src/pilot/models/pilot-paper-quadrotor-cpu.safetensors
train: configs/pilot-cpu.yaml
out: runs/dagger-paper-cpu
platform: quadrotor
arena: train
rounds: 3
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
