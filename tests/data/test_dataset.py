"""The torch Dataset over a store: shapes, history padding, episode selection."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from pilot.data import CollectConfig, DemoStore, collect  # noqa: E402
from pilot.data.dataset import DemoDataset  # noqa: E402


@pytest.fixture(scope="module")
def store_path(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "q.zarr"
    collect(CollectConfig(episodes=2, out=str(out), progress=False))
    return out


def test_sample_shapes_and_dtypes(store_path):
    ds = DemoDataset(store_path, history=10)
    sample = ds[0]
    k, M, m1, n, H, K = 10, 3, 6, 3, 15, 10
    expected = {"depth_m": (k, 64, 112), "velocity_b": (k, 3), "goal_direction_b": (3,),
                "goal_distance_m": (1,), "control_points_b": (M, m1, n),
                "accel_cmd_b": (H, n), "halfspace_normals_b": (H, K, n),
                "halfspace_offsets_b": (H, K), "velocity_normals_b": (10, n),
                "acceleration_normals_b": (10, n), "headings_b": (M * 5 - 2, n)}
    assert {key: tuple(v.shape) for key, v in sample.items()} == expected
    assert all(v.dtype == torch.float32 for v in sample.values())
    assert torch.isclose(sample["goal_direction_b"].norm(), torch.tensor(1.0))
    assert float(sample["depth_m"].max()) <= 7.0 + 1e-3


def test_history_is_padded_with_the_first_frame_of_the_episode(store_path):
    ds = DemoDataset(store_path, history=4, skip_fallbacks=False)
    store = DemoStore(store_path)
    ends = store.episode_ends()
    depth = store.read("depth_mm").astype(np.float32) / 1000
    second = int(ends[0])  # the first step of episode 1
    assert ds.history_steps(second).tolist() == [second] * 4
    assert ds.history_steps(second + 2).tolist() == [second] * 2 + [second + 1, second + 2]
    sample = ds[second + 2]  # no fallbacks skipped: sample i is step i
    assert np.array_equal(sample["depth_m"][0].numpy(), depth[second])
    assert np.array_equal(sample["depth_m"][-1].numpy(), depth[second + 2])
    # well inside an episode, the history is the k previous steps
    assert ds.history_steps(10).tolist() == [7, 8, 9, 10]


def test_episode_selection(store_path):
    ends = DemoStore(store_path).episode_ends()
    first = DemoDataset(store_path, episodes=[0], skip_fallbacks=False)
    second = DemoDataset(store_path, episodes=[1], skip_fallbacks=False)
    assert len(first) == ends[0] and len(second) == ends[1] - ends[0]
    with pytest.raises(ValueError, match="has 2 episodes"):
        DemoDataset(store_path, episodes=[5])
