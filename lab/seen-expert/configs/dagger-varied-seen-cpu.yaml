# the shipped generalist's recipe (lab/generalization/configs/pilot-varied-cpu.yaml, then DAgger in
# `varied` as lab/generalization/configs/dagger-varied-cpu.yaml) with the expert that knows only what the
# camera has shown (`knowledge: seen`, pilot.expert.seen) as the labeller throughout: its
# demonstrations are round 0 (lab/seen-expert/configs/pilot-varied-seen-cpu.yaml) and it labels every round.
# Same scenes, seeds and recipe as the shipped run otherwise; 2 rounds (the shipped one's).
#   pilot dagger --config lab/seen-expert/configs/dagger-varied-seen-cpu.yaml --workers 2
# Ship rule, written before this config's students or its init flew an evaluation arena
# (the same as the other seen runs'): the last round's student replaces the shipped `pilot`
# if, at `--seed 5000` (100 trials a cell, onnxruntime), its Narrow Gap SR is at least 5
# points above the shipped student's (79 %) and each other arena's at least the shipped
# student's minus 2 points.
data: [data/quadrotor-varied-seen.zarr]
init: runs/pilot-varied-seen-cpu/model.safetensors
train: lab/seen-expert/configs/pilot-varied-seen-cpu.yaml
out: runs/dagger-varied-seen-cpu
platform: quadrotor
arena: varied
rounds: 2
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 100000         # episode i: scene and sensor noise of seed 100000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j
select: last         # declared above: the last round is the candidate
planner_options:
  knowledge: seen     # the labeller knows what the camera has shown (pilot.expert.seen)
