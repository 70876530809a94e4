# The paper preset (full-width ResNet-18, 128-channel TCN; 11.6 M parameters) trained as the
# paper trains it (Table II: Adam 1e-4, constant, batch 64, 200 epochs), on a GPU:
# scripts/train_paper_preset.sh runs the whole recipe. On this project's 2-core CPU the
# preset trains at 31 samples/s (float32; 66 with bf16, benchmarks/bench_train.py), about
# 58 h for 200 epochs of the 33 k demonstration steps: not run here.
dataset: data/quadrotor-dart.zarr
out: runs/pilot-paper-gpu
preset: paper
policy: {variant: pilot}
epochs: 200
batch_size: 64
window: 8
learning_rate: 0.0001
lr_schedule: constant
validation_fraction: 0.1
success_only: true
seed: 0
loss: {lower: 0.1, upper: 0.1, continuity: 0.1, obstacle: 1.0}
device: auto   # CUDA when torch sees it
bf16: true     # autocast on CUDA
workers: 4     # DataLoader processes
threads: 0
