# The fixed-wing pilot of the paper protocol: the fixed-wing expert's demonstrations with DART
# noise (1.5 m/s) in its training arenas; the goal feature saturated at 18 m, not 1 m (the
# plan's reach at the aircraft's top speed: 1.5 s x 12 m/s), since with 1 m the feature is
# a unit vector on every step it flies (its goal sphere is 3 m).
# Made by `pilot make pilot-fixedwing` (src/pilot/rollout/make.py); paths are relative to the make's root.
name: pilot-fixedwing
platform: fixedwing
planner: pilot
stem: pilot-fixedwing-cpu
protocol: "paper protocol: the fixed-wing expert's demonstrations with DART noise (1.5 m/s) in the fixed-wing training arenas (train); the goal feature saturated at 18 m, the plan's reach at top speed (paper eq. 14 with r = 18 m)"
collect:
  - {platform: fixedwing, arena: train, episodes: 400, seed: 0, workers: 1, perturb_mps: 1.5,
     out: data/fixedwing-dart.zarr}
train:
  dataset: data/fixedwing-dart.zarr
  out: runs/pilot-fixedwing-g18-cpu
  policy: {variant: pilot, goal_saturation_m: 18.0}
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
