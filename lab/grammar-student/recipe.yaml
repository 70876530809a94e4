# A student for scenes nobody drew: the expert's demonstrations with DART noise in the
# training grammar (every element kind of pilot.world.grammar; the six evaluation arenas and
# the held-out families stay out), a student trained on them (training seed 0, 6 epochs),
# then two DAgger rounds in the grammar with the expert as the labeller. Declared
# 2026-12-24 before any stage ran; the rule that would ship a round is in README.md.
#   pilot make lab/grammar-student/recipe.yaml --out make/pilot-grammar
name: pilot-grammar
platform: quadrotor
planner: pilot
stem: pilot-grammar-quadrotor-cpu
protocol: "grammar: expert demonstrations with DART noise in the training grammar, then two DAgger rounds in it with the expert as the labeller"
collect:
  - {platform: quadrotor, arena: grammar, episodes: 1000, seed: 0, workers: 2, perturb_mps: 0.5,
     out: data/quadrotor-grammar.zarr}
train:
  dataset: [data/quadrotor-grammar.zarr]
  out: runs/pilot-grammar-cpu
  policy: {variant: pilot}
  preset: cpu
  epochs: 6
  batch_size: 64
  window: 8
  learning_rate: 0.0005
  lr_schedule: cosine
  validation_fraction: 0.1
  success_only: true
  seed: 0
  loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
  threads: 1
dagger:
  out: runs/dagger-grammar-cpu
  platform: quadrotor
  arena: grammar
  rounds: 2
  episodes: 100
  epochs: 3
  learning_rate: 0.00025
  beta: 0.5
  seed: 100000
  eval_episodes: 20
  select: last
  workers: 2
ship_round: 2
