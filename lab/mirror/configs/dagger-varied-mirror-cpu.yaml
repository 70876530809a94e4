# the shipped generalist's DAgger (lab/generalization/configs/dagger-varied-cpu.yaml, 2 rounds as
# shipped) from the mirror-trained student of lab/mirror/configs/pilot-varied-mirror-scratch-cpu.yaml,
# whose `mirror: true` every round inherits. 2 epochs a round (x2 windows with the mirror:
# 4/3 of the shipped rounds' 3 epochs' steps; 1.5 is not an epoch count).
#   pilot dagger --config lab/mirror/configs/dagger-varied-mirror-cpu.yaml --workers 2
# Ship rule, written 2026-12-20 before this config's students or its init flew an
# evaluation arena (the same as the other Narrow Gap runs'): the last round's student
# replaces the shipped `pilot` if, at `--seed 5000` (100 trials a cell, onnxruntime), its
# Narrow Gap SR is at least 5 points above the shipped student's (79 %, so >= 84 %) and each
# other arena's at least the shipped student's minus 2 points (shipped at seed 5000:
# Sparse 99, Moderate 99, Dense 95, Tilted 96, Cube 87; lab/validation-seeds/validation-5000/pilot/).
data: [data/quadrotor-varied.zarr]
init: runs/pilot-varied-mirror-scratch-cpu/model.safetensors
train: lab/mirror/configs/pilot-varied-mirror-scratch-cpu.yaml
out: runs/dagger-varied-mirror-cpu
platform: quadrotor
arena: varied
rounds: 2
episodes: 100        # flown per round
epochs: 2            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
select: last         # declared above: the last round is the candidate
# Its control, declared 2026-12-20 before it flew: the shipped recipe itself re-run on the
# same VM and store (lab/generalization/configs/pilot-varied-cpu.yaml, then lab/generalization/configs/dagger-varied-cpu.yaml with
# --rounds 2), measured at the same seeds; a reproduction, not a candidate for shipping.
