"""Shared fixtures: a tiny demonstration store collected once per test session."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def small_store(tmp_path_factory):
    """Two expert episodes on the quadrotor training arena (seeds 0, 1)."""
    from pilot.rollout import CollectConfig, collect

    out = tmp_path_factory.mktemp("store") / "q.zarr"
    collect(CollectConfig(episodes=2, out=str(out), progress=False))
    return out
