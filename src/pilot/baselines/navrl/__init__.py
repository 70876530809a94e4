"""The NavRL-style baseline (``pilot.planners.make("navrl")``): a Beta-PPO policy on 144 rays
cast through the voxel map. See :mod:`pilot.baselines.navrl.planner`."""
