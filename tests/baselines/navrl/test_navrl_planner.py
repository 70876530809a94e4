"""The ``navrl`` planner in the harness: a seeded flight replays, the policy sees only the
map (never the arena), ONNX and torch fly the same, its events, and its errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pilot.baselines.navrl import observation as nav
from pilot.baselines.navrl.network import NavRLNetwork, export_onnx
from pilot.errors import CheckpointError, ConfigError
from pilot.planners import make
from pilot.sim.episode import Episode, run_episode
from pilot.world import make_arena


@pytest.fixture(scope="module")
def weights(tmp_path_factory):
    """A seeded network leaning toward the goal (x_g), as .safetensors and .onnx."""
    from safetensors.torch import save_file

    torch.manual_seed(0)
    network = NavRLNetwork()
    with torch.no_grad():
        network.alpha.bias[0] = 1.5  # mean action ≈ 0.7 along x_g: forward at ~0.8 m/s
    out = tmp_path_factory.mktemp("navrl")
    save_file(network.state_dict(), str(out / "navrl.safetensors"))
    return out / "navrl.safetensors", export_onnx(network, out / "navrl.onnx")


@pytest.mark.slow
def test_a_seeded_flight_replays_and_counts_its_events(weights):
    _, onnx = weights
    arena = make_arena("quadrotor", "moderate", 1000)
    first = run_episode(make("navrl", checkpoint=str(onnx)), arena, 1000)
    again = run_episode(make("navrl", checkpoint=str(onnx)), arena, 1000)
    np.testing.assert_array_equal(first.position, again.position)
    assert first.events == again.events
    assert first.planner == "navrl"
    assert first.events.get("direct", 0) + first.events.get("shield", 0) > 0


def test_onnx_and_torch_fly_the_same(weights):
    safetensors, onnx = weights
    arena = make_arena("quadrotor", "sparse", 1001)
    episode = Episode(arena, 1001)
    observation = episode.reset()
    planners = [make("navrl", checkpoint=str(p), shield=False, gating=False)
                for p in (onnx, safetensors)]
    for planner in planners:
        planner.reset(episode.context())
    for _ in range(5):
        plans = [planner.plan(observation) for planner in planners]
        np.testing.assert_allclose(plans[0].velocity_command_w, plans[1].velocity_command_w,
                                   atol=1e-5)
        observation = episode.advance(plans[0])


def test_the_planner_sees_the_map_not_the_arena(weights, monkeypatch):
    _, onnx = weights
    planner = make("navrl", checkpoint=str(onnx))
    assert not planner.needs_privileged
    arena = make_arena("quadrotor", "dense", 1002)
    episode = Episode(arena, 1002)
    observation = episode.reset()
    planner.reset(episode.context())

    def forbidden(*args, **kwargs):
        raise AssertionError("the planner touched the arena")

    for method in ("sdf", "raycast", "surface_points"):
        monkeypatch.setattr(type(arena), method, forbidden)
    plan = planner.plan(observation)  # no arena reaches it
    assert plan.velocity_command_w.shape == (3,)
    assert set(plan.info) >= {"map_s", "rays_s", "policy_s", "shield_s", "events"}


def test_the_speed_is_clipped_and_the_gate_flies_straight_at_the_goal(weights):
    _, onnx = weights
    arena = make_arena("quadrotor", "narrow_gap", 1000)  # the walls stand far ahead
    episode = Episode(arena, 1000)
    observation = episode.reset()
    planner = make("navrl", checkpoint=str(onnx), inflation_voxels=0)
    planner.reset(episode.context())
    plan = planner.plan(observation)
    assert planner.map.config.inflation_voxels == (0, 0, 0)
    assert plan.info["events"] == ["direct"]
    to_goal = arena.goal - observation.position_w
    np.testing.assert_allclose(plan.velocity_command_w,
                               to_goal / np.linalg.norm(to_goal) * nav.ACTION_LIMIT_MPS)


def test_the_shipped_policy_flies_by_name_with_its_provenance():
    import json

    from pilot.models import SHIPPED_BASELINES, shipped_files

    files = shipped_files("navrl")
    assert SHIPPED_BASELINES[("quadrotor", "navrl")] == files["onnx"].stem
    planner = make("navrl")
    assert planner.policy.session is not None  # the shipped ONNX, on onnxruntime
    provenance = json.loads(files["json"].read_text())
    assert provenance["model"] == files["safetensors"].name
    assert provenance["sha256"] and provenance["commands"] == ["pilot make navrl"]
    assert provenance["made_with"][0].startswith("pilot train-rl")
    assert provenance["kept"] in provenance["history"]
    assert files["safetensors"].stat().st_size < 2e6
    arena = make_arena("quadrotor", "sparse", 1000)
    log = run_episode(planner, arena, 1000)
    assert log.outcome in ("success", "timeout", "collision", "out_of_bounds")
    assert len(log.position) > 20


def test_bad_options_and_files_are_one_clear_error(weights, tmp_path):
    with pytest.raises(ConfigError, match="action_limit"):
        make("navrl", checkpoint=str(weights[1]), action_limit="0")
    with pytest.raises(ConfigError, match=r"action_limit=50\.0 is outside its domain"):
        make("navrl", checkpoint=str(weights[1]), action_limit="50")
    with pytest.raises(ConfigError, match="inflation_voxels"):
        make("navrl", checkpoint=str(weights[1]), inflation_voxels="-1")
    with pytest.raises(ConfigError, match="no option 'radius'"):
        make("navrl", radius="1")
    with pytest.raises(CheckpointError, match="does not exist"):
        make("navrl", checkpoint=str(tmp_path / "none.onnx"))
    (tmp_path / "bad.onnx").write_bytes(b"not onnx")
    with pytest.raises(CheckpointError, match="cannot load"):
        make("navrl", checkpoint=str(tmp_path / "bad.onnx"))
    planner = make("navrl", checkpoint=str(weights[1]))
    with pytest.raises(ConfigError, match="quadrotor only"):
        planner.reset(Episode(make_arena("fixedwing", "sparse", 0), 0).context())
