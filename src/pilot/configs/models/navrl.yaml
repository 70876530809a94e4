# The NavRL-style baseline: PPO (Stable-Baselines3, Beta policy) on exact ray casts in the
# varied training scenes, 6.5e6 env steps on 64 scenes stepped together (one hour on the
# 2-core VM); the best held-out success rate is kept. Made by `pilot make navrl`
# (src/pilot/rollout/make.py); paths are relative to the make's root.
# tools/ship_navrl.py also draws its learning curve into docs/.
name: navrl
platform: quadrotor
planner: navrl
stem: navrl-quadrotor-cpu
protocol: "NavRL-style PPO (Stable-Baselines3, Beta policy) on exact ray casts in the varied training scenes; best held-out success rate kept"
train_rl:
  out: runs/navrl-batch
  total_steps: 6500032
  seed: 0
  envs: 64
  arena: varied
  eval_every_steps: 500000
  eval_episodes: 20
