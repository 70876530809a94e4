# lab/walls-dagger/configs/dagger-varied-walls-cpu.yaml with one change, the labeller. There the
# privileged expert labelled the student's states near walls with turns toward openings the
# camera had not shown (lab/narrow-gap/wall_labels.py: 18-25 % of the steps before a wall), and
# the Narrow Gap fell from 79 to 55 / 59 % at `--seed 5000`. Here the expert knows only
# what the episode's depth frames have shown (`knowledge: seen`, pilot.expert.seen):
# its half-spaces and guide come from the seen surface, unknown space free. Same scenes,
# seeds, rounds, round-0 data (the privileged expert's varied demonstrations) and recipe.
#   pilot dagger --config lab/walls-dagger/configs/dagger-varied-walls-seen-cpu.yaml --workers 2
# Ship rule, written before any of its students flew an evaluation arena (the same as the
# privileged run's): the last round's student replaces the shipped `pilot` if, at
# `--seed 5000` (100 trials a cell, onnxruntime), its Narrow Gap SR is at least 5 points
# above the shipped student's (79 %) and each other arena's at least the shipped student's
# minus 2 points.
data: [data/quadrotor-varied.zarr]
init: lab/candidates/pilot-varied-r2/pilot-quadrotor-cpu.safetensors  # the pilot shipped then
train: lab/generalization/configs/pilot-varied-cpu.yaml
out: runs/dagger-varied-walls-seen-cpu
platform: quadrotor
arena: varied-walls
rounds: 2
episodes: 100        # flown per round
epochs: 3            # per round, warm-started from the round before
learning_rate: 0.00025
beta: 0.5            # the expert flies beta**r of round r's steps
seed: 200000         # episode i: scene and sensor noise of seed 200000 + i
eval_episodes: 20    # held-out scenes per round, seeds 900000 + j (varied-walls)
select: last         # declared above: the last round is the candidate
planner_options:
  knowledge: seen     # the labeller knows what the camera has shown (pilot.expert.seen)
