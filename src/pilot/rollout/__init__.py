"""Jobs that fly planners and record what they did: ``pilot collect`` (the expert's
demonstrations into a :class:`pilot.data.DemoStore`).

Above the simulator, the planners and the data layer; below only the CLI. (Collection
lives here, not in ``pilot.data``, so that the data layer, which training reads, imports
no simulator and no planner: ``data`` → ``planners`` → ``policy`` → ``data`` would be a
package cycle.)
"""

from pilot.rollout.collect import CollectConfig, CollectResult, collect
from pilot.rollout.record import record_demonstration

__all__ = ["CollectConfig", "CollectResult", "collect", "record_demonstration"]
