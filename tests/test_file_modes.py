"""Files the toolkit writes atomically get the mode any file written here gets (the umask's),
not a temporary file's 0600: a checkpoint or a log shared on a multi-user machine stays
readable by the group and others when the umask allows it."""

from __future__ import annotations

import os
import stat

import pytest


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield 0o644
    os.umask(old)


def test_a_checkpoint_is_written_with_the_umasks_mode(tmp_path, umask_022):
    import torch

    from pilot.policy.checkpoint import save_checkpoint
    from pilot.policy.config import PolicyConfig
    from pilot.policy.model import PilotPolicy

    torch.manual_seed(0)
    model = PilotPolicy(PolicyConfig.from_variant("pilot", encoder_width=4, tcn_channels=16,
                                                  mlp_hidden=32))
    assert _mode(save_checkpoint(model, tmp_path / "m.safetensors")) == umask_022


def test_an_episode_log_is_written_with_the_umasks_mode(tmp_path, umask_022):
    from pilot.planners import make
    from pilot.sim import EpisodeConfig, run_episode
    from pilot.world import make_arena

    config = EpisodeConfig(depth_height=16, depth_width=28, vehicle={"mode": "point_mass"})
    log = run_episode(make("straight"), make_arena("quadrotor", "sparse", 1), 1, config=config)
    path = log.save_npz(tmp_path / "1.npz")
    assert _mode(path) == umask_022
    assert [p.name for p in tmp_path.iterdir()] == ["1.npz"]  # no temporary file left
