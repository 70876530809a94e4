"""The EGO-Planner-style baseline (``pilot.planners.make("ego")``): map, A*, B-spline rebound
optimisation, replan FSM. See :mod:`pilot.baselines.ego.planner`."""
