# The second training seed of the paper-protocol student: configs/pilot-cpu.yaml with seed 1
# (not shipped; its rows in Tables III-V say whether the first seed's orderings hold).
#   pilot train --config lab/paper-ablations/configs/pilot-seed1-cpu.yaml
dataset: data/quadrotor-dart.zarr
out: runs/pilot-cpu-seed1
preset: cpu
policy: {variant: pilot}
epochs: 12
batch_size: 64        # samples (paper Table II)
window: 8             # consecutive steps per sequence; 8 sequences per batch
learning_rate: 0.0005 # paper: 1e-4 constant over 200 epochs; our CPU budget allows ~12
lr_schedule: cosine   # to 0 over the run
validation_fraction: 0.1
success_only: true
seed: 1
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}  # see README (lambda sweep)
threads: 1             # the machine is shared; 2 threads stall when another process runs
