"""Demonstrations: ``pilot collect`` and the zarr episode dataset (DESIGN §2, §10, §12).

The torch ``Dataset`` lives in :mod:`pilot.data.dataset` (imported on demand: torch is
needed only for training).
"""

from pilot.data.collect import CollectConfig, CollectResult, collect
from pilot.data.record import STEP_ARRAYS, Demonstration, record_demonstration
from pilot.data.store import DatasetError, DemoStore

__all__ = ["STEP_ARRAYS", "CollectConfig", "CollectResult", "DatasetError", "DemoStore",
           "Demonstration", "collect", "record_demonstration"]
