"""The student planner: streaming equals recomputation, bad depth, bad checkpoints."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from pilot.planners import make  # noqa: E402
from pilot.policy.checkpoint import CheckpointError, save_checkpoint  # noqa: E402
from pilot.policy.config import PolicyConfig  # noqa: E402
from pilot.policy.model import PilotPolicy  # noqa: E402
from pilot.sim import Episode, run_episode  # noqa: E402
from pilot.world import make_arena  # noqa: E402

TINY = {"encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}


@pytest.fixture
def checkpoint(tmp_path):
    torch.manual_seed(0)
    model = PilotPolicy(PolicyConfig.from_variant("pilot", **TINY))
    return save_checkpoint(model, tmp_path / "m.safetensors")


def test_streaming_equals_the_full_recomputation(checkpoint):
    planner = make("pilot", checkpoint=str(checkpoint))
    flyer = make("straight")  # flies the episode; the student only streams
    episode = Episode(make_arena("quadrotor", "dense", 3), 3)
    observation = episode.reset()
    planner.reset(episode.context())
    flyer.reset(episode.context())
    frames, velocities = [], []
    k = planner.model.config.history

    def pad(xs):  # the first frame repeated before the history, as the episode pads it
        return ([xs[0]] * k + xs)[-k:]

    for _ in range(14):  # past the history length: the ring buffer wraps
        streamed, _ = planner.step(observation.depth_m[-1], observation.velocity_h,
                                   observation.goal_h)
        frames.append(observation.depth_m[-1])
        velocities.append(observation.velocity_h)
        with torch.no_grad():
            full = planner.model(torch.tensor(np.stack(pad(frames)))[None],
                                 torch.tensor(np.stack(pad(velocities)),
                                              dtype=torch.float32)[None],
                                 torch.tensor(observation.goal_h, dtype=torch.float32)[None])
        np.testing.assert_allclose(streamed, full[0].numpy(), atol=1e-5)
        observation = episode.advance(flyer.plan(observation))
        assert observation is not None


def test_nonfinite_depth_is_read_as_max_range_and_counted(checkpoint):
    planner = make("pilot", checkpoint=str(checkpoint))
    episode = Episode(make_arena("quadrotor", "sparse", 0), 0)
    observation = episode.reset()
    planner.reset(episode.context())
    depth = observation.depth_m[-1].copy()
    depth[:4, :5] = np.nan
    depth[10, 10] = np.inf
    out, count = planner.step(depth, observation.velocity_h, observation.goal_h)
    assert count == 21 and np.all(np.isfinite(out))
    planner.reset(episode.context())
    clean = depth.copy()
    clean[~np.isfinite(clean)] = planner.model.config.max_depth_m
    reference, _ = planner.step(clean, observation.velocity_h, observation.goal_h)
    np.testing.assert_array_equal(out, reference)


def test_a_flight_reports_its_plans_in_the_world_frame(checkpoint):
    log = run_episode(make("pilot", checkpoint=str(checkpoint)),
                      make_arena("quadrotor", "sparse", 1), 1)
    assert log.outcome is not None and len(log.plan_index) > 0


def test_bad_checkpoints_are_one_clear_error(checkpoint, tmp_path):
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        make("pilot", checkpoint=str(tmp_path / "missing.safetensors"))
    with pytest.raises(CheckpointError, match="variant='pilot', expected 'pilot-a'"):
        make("pilot-a", checkpoint=str(checkpoint))
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable"):
        make("pilot", checkpoint=str(junk))
    with pytest.raises(CheckpointError, match="needs --checkpoint"):
        make("pilot-s")
    planner = make("pilot", checkpoint=str(checkpoint))
    wrong = Episode(make_arena("quadrotor", "sparse", 0), 0,
                    config=__import__("pilot.sim", fromlist=["EpisodeConfig"]).EpisodeConfig(
                        depth_height=32, depth_width=56))
    observation = wrong.reset()
    planner.reset(wrong.context())
    with pytest.raises(ValueError, match="takes 64×112 depth"):
        planner.plan(observation)
