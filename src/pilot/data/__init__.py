"""Demonstrations as data: the schema, the zarr store and (with torch) the training view.

A low layer: numpy and zarr, nothing from the simulator. ``pilot collect``, which flies the
expert to fill a store, is :mod:`pilot.rollout`. The torch ``Dataset`` lives in
:mod:`pilot.data.dataset` (imported on demand: torch is needed only for training).
"""

from pilot.data.schema import OUTCOMES, STEP_ARRAYS, Demonstration
from pilot.data.store import DatasetError, DemoStore

__all__ = ["OUTCOMES", "STEP_ARRAYS", "DatasetError", "DemoStore", "Demonstration"]
