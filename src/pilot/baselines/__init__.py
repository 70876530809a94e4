"""Non-privileged baselines: planners that see only the observation and build their own map
(``ego``: EGO-Planner-style)."""
