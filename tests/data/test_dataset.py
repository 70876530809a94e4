"""The torch Dataset over a store: shapes, history padding, episode selection."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pilot.data import DemoStore
from pilot.data.dataset import DemoDataset, WindowDataset


@pytest.fixture(scope="module")
def store_path(small_store):
    return small_store


def test_sample_shapes_and_dtypes(store_path):
    ds = DemoDataset(store_path, history=10)
    sample = ds[0]
    k, M, m1, n, H, K = 10, 3, 6, 3, 15, 10
    expected = {"depth_m": (k, 64, 112), "velocity_h": (k, 3), "goal_h": (3,),
                "control_points_h": (M, m1, n),
                "accel_cmd_h": (H, n), "halfspace_normals_h": (H, K, n),
                "halfspace_offsets_h": (H, K), "velocity_normals_h": (10, n),
                "acceleration_normals_h": (10, n), "headings_h": (M * 5 - 2, n)}
    assert {key: tuple(v.shape) for key, v in sample.items()} == expected
    assert all(v.dtype == torch.float32 for v in sample.values())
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


def test_windows_hold_their_history_and_equal_the_per_step_samples(store_path):
    steps = DemoDataset(store_path, history=4, skip_fallbacks=False)
    windows = WindowDataset(store_path, history=4, window=5)
    ends = DemoStore(store_path).episode_ends()
    # the tiling covers every step of every episode, windows never cross an episode
    covered = np.unique(np.concatenate([np.arange(f, f + 5) for f in windows.firsts]))
    assert covered.tolist() == list(range(int(ends[-1])))
    assert all(np.searchsorted(ends, f, side="right") == np.searchsorted(ends, f + 4,
                                                                        side="right")
               for f in windows.firsts)
    item = windows[1]
    first = int(windows.firsts[1])
    assert item["depth_m"].shape[0] == 5 + 4 - 1
    for j in range(5):  # frames j .. j+k-1 of the window are step first+j's history
        sample = steps[first + j]
        assert torch.equal(item["depth_m"][j:j + 4], sample["depth_m"])
        assert torch.equal(item["control_points_h"][j], sample["control_points_h"])


def test_several_stores_concatenate_their_episodes(store_path):
    one = DemoDataset(store_path, skip_fallbacks=False)
    two = DemoDataset([store_path, store_path], skip_fallbacks=False)
    steps = DemoStore(store_path).committed.steps
    assert len(two) == 2 * len(one) and list(two.store_episodes) == [0, 2, 4]
    np.testing.assert_array_equal(two.ends, np.concatenate([one.ends, one.ends + steps]))
    for i in (0, len(one) - 1):  # the second copy's samples are the first's
        a, b = two[i], two[len(one) + i]
        for key in a:
            assert torch.equal(a[key], b[key]), key
    # the history never reaches back into the other store's last episode
    assert two.history_steps(steps)[0] == steps
    with pytest.raises(ValueError, match="have 4 episodes"):
        DemoDataset([store_path, store_path], episodes=[4])


def test_success_only_per_store(store_path, tmp_path):
    import shutil

    failed = tmp_path / "failed.zarr"
    shutil.copytree(store_path, failed)
    DemoStore(failed, mode="r+").array("episode_outcome")[:] = 1  # both: collisions
    assert len(DemoDataset([store_path, failed], success_only=True).episodes) == 2
    kept = DemoDataset([store_path, failed], success_only=[True, False]).episodes
    np.testing.assert_array_equal(kept, [0, 1, 2, 3])
    with pytest.raises(ValueError, match="2 flags for 1 stores"):
        DemoDataset(store_path, success_only=[True, False])


def test_a_mirror_flips_the_depth_columns_negates_y_and_undoes_itself(store_path):
    from pilot.data.dataset import VECTORS, mirror

    sample = WindowDataset(store_path, history=4, window=3)[0]
    mirrored = mirror(sample)
    assert torch.equal(mirrored["depth_m"], sample["depth_m"].flip(-1))
    for key in VECTORS:
        assert torch.equal(mirrored[key][..., 1], -sample[key][..., 1]), key
        assert torch.equal(mirrored[key][..., [0, 2]], sample[key][..., [0, 2]]), key
    for key in ("halfspace_offsets_h", "valid"):
        assert torch.equal(mirrored[key], sample[key])
    twice = mirror(mirrored)
    assert all(torch.equal(twice[key], sample[key]) for key in sample)


def test_a_mirrored_dataset_holds_each_window_and_then_its_mirror_image(store_path):
    from pilot.data.dataset import mirror

    plain = WindowDataset(store_path, history=4, window=3)
    both = plain.subset(plain.episodes, mirror=True)
    assert len(both) == 2 * len(plain)
    i = len(plain) - 1
    assert torch.equal(both[i]["goal_h"], plain[i]["goal_h"])
    assert all(torch.equal(both[len(plain) + i][key], value)
               for key, value in mirror(plain[i]).items())


def test_every_loss_term_is_the_same_on_a_sample_and_its_mirror_image(store_path):
    """The mirror is an isometry of plan and constraints alike: every term of the paper's
    loss must agree on a (wrong) plan and the sample and on their mirror images, which
    fails if a constraint is left unmirrored."""
    from pilot.data.dataset import mirror
    from pilot.policy.config import LossWeights, PolicyConfig
    from pilot.policy.loss import PilotLoss

    ds = WindowDataset(store_path, history=4, window=3)
    bounds = ds.bounds
    loss = PilotLoss(PolicyConfig(), LossWeights(), bounds["velocity"], bounds["acceleration"],
                     bounds["min_speed"])
    torch.manual_seed(0)
    active: set[str] = set()
    for i in range(0, len(ds), max(1, len(ds) // 4)):
        sample = ds[i]
        targets = {k: v for k, v in sample.items()
                   if k not in ("depth_m", "velocity_h", "goal_h", "valid")}
        # 2 m of noise on the expert's plan, so that the constraints are violated somewhere
        prediction = targets["control_points_h"] + 2.0 * torch.randn_like(
            targets["control_points_h"])
        mirrored = mirror({**targets, "depth_m": sample["depth_m"]})
        _, terms = loss(prediction, targets)
        _, flipped = loss(prediction * torch.tensor([1.0, -1.0, 1.0]),
                          {k: mirrored[k] for k in targets})
        assert set(terms) == set(flipped)
        for name in terms:
            torch.testing.assert_close(flipped[name], terms[name], rtol=1e-5, atol=1e-6)
        active |= {name for name, value in terms.items() if float(value) > 0}
    assert {"imitation", "upper", "continuity", "obstacle"} <= active
