# The shipped quadrotor generalist (the default student): the expert's demonstrations with
# DART noise in the varied and varied-walls training families, a student trained on both
# (training seed 2, 6 epochs), then one DAgger round in varied with the expert as the
# labeller; round 1 ships (lab/wall-demos/README.md: it passed a ship rule declared before
# it flew, at fresh seeds).
# Made by `pilot make pilot` (src/pilot/rollout/make.py); paths are relative to the make's
# root. The run that shipped it was rebuilt from nothing bit for bit (benchmarks/
# bench_generalist.py).
name: pilot
platform: quadrotor
planner: pilot
stem: pilot-quadrotor-cpu
protocol: "generalist: expert demonstrations with DART noise in the varied and varied-walls training families, then one DAgger round in varied with the expert as the labeller"
collect:
  - {platform: quadrotor, arena: varied, episodes: 500, seed: 0, workers: 2, perturb_mps: 0.5,
     out: data/quadrotor-varied.zarr}
  - {platform: quadrotor, arena: varied-walls, episodes: 500, seed: 0, workers: 2,
     perturb_mps: 0.5, out: data/quadrotor-varied-walls.zarr}
train:
  dataset: [data/quadrotor-varied.zarr, data/quadrotor-varied-walls.zarr]
  out: runs/pilot-varied-walldemos-seed2-cpu
  policy: {variant: pilot}
  preset: cpu
  epochs: 6
  batch_size: 64          # samples (paper Table II)
  window: 8               # consecutive steps per sequence; 8 sequences per batch
  learning_rate: 0.0005   # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
  lr_schedule: cosine     # to 0 over the run
  validation_fraction: 0.1
  success_only: true
  seed: 2
  loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # lab/first-student (the lambda sweep)
  threads: 1              # 2 threads stall when another process shares the 2 cores
dagger:                   # train, init and data: the train stage's
  out: runs/dagger-varied-walldemos-seed2-cpu
  platform: quadrotor
  arena: varied
  rounds: 1
  episodes: 100           # flown per round
  epochs: 3               # per round, warm-started from the round before
  learning_rate: 0.00025
  beta: 0.5               # the expert flies beta**r of round r's steps
  seed: 100000            # episode i: scene and sensor noise of seed 100000 + i
  eval_episodes: 20       # held-out scenes per round, seeds 900000 + j
  select: last
  workers: 2
ship_round: 1
