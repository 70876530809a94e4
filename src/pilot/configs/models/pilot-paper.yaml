# The paper-protocol quadrotor student: the pilot variant (k = 10, TCN), CPU preset, trained on the expert's demonstrations with DART noise in the cylinder training arenas, as the paper trains PILOT.
# Made by `pilot make pilot-paper` (src/pilot/rollout/make.py); paths are relative to the make's root.
name: pilot-paper
platform: quadrotor
planner: pilot-paper
stem: pilot-paper-quadrotor-cpu
protocol: "paper: expert demonstrations with DART noise in the cylinder training arenas (train), as the paper trains PILOT"
collect:
  - {platform: quadrotor, arena: train, episodes: 400, seed: 0, workers: 2, perturb_mps: 0.5,
     out: data/quadrotor-dart.zarr}
train:
  dataset: data/quadrotor-dart.zarr
  out: runs/pilot-cpu
  policy: {variant: pilot}
  preset: cpu
  epochs: 12
  batch_size: 64          # samples (paper Table II)
  window: 8               # consecutive steps per sequence; 8 sequences per batch
  learning_rate: 0.0005   # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
  lr_schedule: cosine     # to 0 over the run
  validation_fraction: 0.1
  success_only: true
  seed: 0
  loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # lab/first-student (the lambda sweep)
  threads: 1              # 2 threads stall when another process shares the 2 cores
