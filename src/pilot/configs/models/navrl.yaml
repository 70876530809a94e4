# The NavRL-style baseline: PPO (Stable-Baselines3, Beta policy) on exact ray casts in the
# varied training scenes, 1e6 env steps on 8 envs; the best held-out success rate is kept.
# Made by `pilot make navrl` (src/pilot/rollout/make.py); paths are relative to the make's
# root. tools/ship_navrl.py also draws its learning curve into docs/.
name: navrl
platform: quadrotor
planner: navrl
stem: navrl-quadrotor-cpu
protocol: "NavRL-style PPO (Stable-Baselines3, Beta policy) on exact ray casts in the varied training scenes; best held-out success rate kept"
train_rl:
  out: runs/navrl-cpu
  total_steps: 1000000
  seed: 0
  envs: 8
  n_steps: 256
  batch_size: 128
  arena: varied
  eval_every_steps: 100000
  eval_episodes: 20
