"""ONNX export and the streaming runtime: parity with torch, metadata, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pilot.cli import main
from pilot.deploy import Runtime, RuntimeInputError
from pilot.deploy.export import export_onnx, last_output_taps, weights_sha256
from pilot.planners import make
from pilot.policy.checkpoint import load_checkpoint, save_checkpoint
from pilot.policy.config import PolicyConfig
from pilot.policy.model import PilotPolicy
from pilot.sim import Episode
from pilot.world import make_arena

TINY = {"encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("onnx")
    torch.manual_seed(0)
    model = PilotPolicy(PolicyConfig.from_variant("pilot", **TINY))
    model.set_target_statistics(torch.rand(3, 6, 3), 0.5 + torch.rand(3, 6, 3))
    checkpoint = save_checkpoint(model, tmp / "m.safetensors")
    return checkpoint, export_onnx(checkpoint, tmp / "m.onnx")


def recorded_inputs(steps: int = 13):
    """Depth, velocity and goal of a real flight (the straight planner flies it)."""
    episode = Episode(make_arena("quadrotor", "dense", 2), 2)
    observation = episode.reset()
    flyer = make("straight")
    flyer.reset(episode.context())
    out = []
    for _ in range(steps):
        out.append((observation.depth_m[-1], observation.velocity_h, observation.goal_h))
        observation = episode.advance(flyer.plan(observation))
    return out


def test_onnxruntime_agrees_with_torch_streaming(exported):
    checkpoint, onnx_path = exported
    runtime = Runtime(onnx_path)
    planner = make("pilot", checkpoint=str(checkpoint), backend="torch")
    episode = Episode(make_arena("quadrotor", "dense", 2), 2)
    planner.reset(episode.context())
    for depth, velocity, goal in recorded_inputs():
        torch_out = planner.network.step(depth, velocity, goal)
        onnx_out = runtime.step(depth, velocity, goal)
        assert onnx_out.shape == runtime.output_shape
        np.testing.assert_allclose(onnx_out, torch_out, atol=1e-4)
    # reset starts a new flight: the first step again fills the buffer with its feature
    runtime.reset()
    planner.reset(episode.context())
    depth, velocity, goal = recorded_inputs(1)[0]
    np.testing.assert_allclose(runtime.step(depth, velocity, goal),
                               planner.network.step(depth, velocity, goal), atol=1e-4)


@pytest.mark.parametrize("variant", ["pilot-h5", "pilot-h15", "pilot-a"])
def test_every_history_and_target_streams_like_torch(variant, tmp_path):
    """The export evaluates the TCN only where the newest output needs it; for k = 5 the
    taps reach the causal padding in every layer, for k = 15 in none."""
    torch.manual_seed(1)
    model = PilotPolicy(PolicyConfig.from_variant(variant, **TINY))
    model.set_target_statistics(torch.rand(model.config.output_shape),
                                0.5 + torch.rand(model.config.output_shape))
    checkpoint = save_checkpoint(model, tmp_path / "m.safetensors")
    runtime = Runtime(export_onnx(checkpoint, tmp_path / "m.onnx"))
    planner = make(variant, checkpoint=str(checkpoint), backend="torch")
    planner.reset(Episode(make_arena("quadrotor", "dense", 2), 2).context())
    for depth, velocity, goal in recorded_inputs(17):
        np.testing.assert_allclose(runtime.step(depth, velocity, goal),
                                   planner.network.step(depth, velocity, goal), atol=1e-4)


def test_last_output_taps_of_the_paper_tcn():
    layers = last_output_taps(10, 3, (1, 2, 4))
    assert [times for times, _ in layers] == [[1, 3, 5, 7, 9], [1, 5, 9], [9]]
    assert layers[2][1] == [1, 5, 9]
    assert layers[1][1][:3] == [-1, -1, 1]  # h2 at t = 1 reads h1 at −3, −1 (padding), 1
    assert layers[0][1][:3] == [-1, 0, 1]


def test_metadata_records_the_config_and_the_weights(exported):
    checkpoint, onnx_path = exported
    runtime = Runtime(onnx_path)
    model, _ = load_checkpoint(checkpoint)
    assert runtime.config == model.config.to_dict()
    assert runtime.weights_sha256 == weights_sha256(model)
    assert runtime.depth_shape == (64, 112)
    curve = runtime.trajectory(runtime.step(*recorded_inputs(1)[0]))
    assert curve.position(np.array([0.0, 0.5])).shape == (2, 3)


def test_bad_inputs_fail_before_inference(exported):
    runtime = Runtime(exported[1])
    depth, velocity, goal = recorded_inputs(1)[0]
    with pytest.raises(RuntimeInputError, match=r"float\[64, 112\]"):
        runtime.step(depth[:32], velocity, goal)
    with pytest.raises(RuntimeInputError, match="millimetres"):
        runtime.step((depth * 1000).astype(np.uint16), velocity, goal)
    with pytest.raises(RuntimeInputError, match="millimetres"):
        runtime.step(depth * 1000, velocity, goal)
    with pytest.raises(RuntimeInputError, match="velocity_h"):
        runtime.step(depth, [np.nan, 0, 0], goal)
    # any layout of 3 numbers is a vector: a [1, 3] velocity beside a flat goal
    outputs = []
    for v in (np.reshape(velocity, (1, 3)), velocity):
        runtime.reset()  # both a flight's first step
        outputs.append(runtime.step(depth, v, goal))
    np.testing.assert_array_equal(*outputs)
    with pytest.raises(RuntimeInputError, match="goal_h must be 3"):
        runtime.step(depth, velocity, [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(RuntimeInputError, match=r"got values in \[-1"):
        runtime.step(np.where(depth > 3, -1.0, depth).astype(np.float32), velocity, goal)
    runtime.reset()
    noisy = depth.copy()
    noisy[0, :3] = np.nan
    noisy[1, 0] = np.inf
    with pytest.raises(RuntimeInputError, match="velocity_h"):
        runtime.step(noisy, [np.inf, 0, 0], goal)
    assert runtime.nonfinite_pixels == 0  # a refused step counts nothing
    assert np.all(np.isfinite(runtime.step(noisy, velocity, goal)))
    assert runtime.nonfinite_pixels == runtime.last_nonfinite_pixels == 4
    # float64 metres are metres: the same plan as float32
    runtime.reset()
    plan32 = runtime.step(depth, velocity, goal)
    runtime.reset()
    np.testing.assert_array_equal(runtime.step(depth.astype(np.float64), velocity, goal), plan32)


def test_incompatible_files_are_named(exported, tmp_path):
    with pytest.raises(RuntimeInputError, match="variant='pilot', expected 'pilot-a'"):
        Runtime(exported[1], expect={"variant": "pilot-a"})
    import onnx

    older = onnx.load(str(exported[1]))
    for entry in older.metadata_props:
        if entry.key == "schema_version":
            entry.value = "1"  # the layout before the graph was slimmed
    onnx.save(older, str(tmp_path / "v1.onnx"))
    with pytest.raises(RuntimeInputError, match="schema version '1'; this pilot reads version 2"):
        Runtime(tmp_path / "v1.onnx")
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"\x00garbage")
    with pytest.raises(RuntimeInputError, match="not a loadable ONNX"):
        Runtime(junk)
    with pytest.raises(RuntimeInputError, match="no such ONNX"):
        Runtime(tmp_path / "missing.onnx")


def test_pilot_s_exports_and_streams(tmp_path):
    model = PilotPolicy(PolicyConfig.from_variant("pilot-s", **TINY)).eval()
    path = export_onnx(save_checkpoint(model, tmp_path / "s.safetensors"), tmp_path / "s.onnx")
    depth, velocity, goal = recorded_inputs(1)[0]
    with torch.no_grad():
        expected = model(torch.tensor(depth)[None, None],
                         torch.tensor(velocity, dtype=torch.float32)[None, None],
                         torch.tensor(goal, dtype=torch.float32)[None])[0].numpy()
    np.testing.assert_allclose(Runtime(path).step(depth, velocity, goal), expected, atol=1e-4)


def test_export_cli_and_onnx_backend(exported, tmp_path, capsys):
    checkpoint, _ = exported
    assert main(["export", "--checkpoint", str(checkpoint), "--out",
                 str(tmp_path / "c.onnx")]) == 0
    assert "wrote" in capsys.readouterr().out
    out = tmp_path / "eval"
    assert main(["evaluate", "--planner", "pilot", "--checkpoint", str(checkpoint),
                 "--backend", "onnx", "--arena", "sparse", "--trials", "1", "--out", str(out),
                 "--no-progress"]) == 0


def test_shipped_onnx_is_the_shipped_model():
    """The committed export is of the committed weights, in this schema, and flies alike."""
    from pilot.models import SHIPPED_CHECKPOINT, SHIPPED_ONNX

    runtime = Runtime(SHIPPED_ONNX)
    model, _ = load_checkpoint(SHIPPED_CHECKPOINT)
    assert runtime.weights_sha256 == weights_sha256(model)
    planner = make("pilot", backend="torch")
    planner.reset(Episode(make_arena("quadrotor", "dense", 2), 2).context())
    for depth, velocity, goal in recorded_inputs(4):
        np.testing.assert_allclose(runtime.step(depth, velocity, goal),
                                   planner.network.step(depth, velocity, goal), atol=1e-4)


def _frame(value, dtype=np.float32, where=(5, 7)):
    depth = np.full((64, 112), 3.0, dtype=dtype)
    depth[where] = value
    return depth


# (depth, velocity, goal, refused?) — one input rule on both backends
INPUT_RULE = [
    (_frame(np.nan), [1, 0, 0], [5, 0, 0], False),
    (_frame(np.inf), [1, 0, 0], [5, 0, 0], False),
    (_frame(0.0), [1, 0, 0], [5, 0, 0], False),  # an invalid pixel
    (np.full((64, 112), np.nan, dtype=np.float32), [1, 0, 0], [5, 0, 0], False),
    (_frame(-0.5), [1, 0, 0], [5, 0, 0], True),
    (_frame(1e6), [1, 0, 0], [5, 0, 0], True),
    (_frame(1e300, np.float64), [1, 0, 0], [5, 0, 0], True),  # would be inf in float32
    (_frame(3000.0).astype(np.uint16), [1, 0, 0], [5, 0, 0], True),
    (_frame(3.0), [1e30, 0, 0], [5, 0, 0], True),
    (_frame(3.0), [np.nan, 0, 0], [5, 0, 0], True),
    (_frame(3.0), [1, 0, 0], [np.inf, 0, 0], True),
    (_frame(3.0), [1, 0, 0], [5, 0], True),
]


@pytest.mark.parametrize(("depth", "velocity", "goal", "refused"), INPUT_RULE)
def test_both_backends_refuse_and_accept_the_same_inputs(exported, depth, velocity, goal,
                                                         refused):
    checkpoint, onnx_path = exported
    context = Episode(make_arena("quadrotor", "dense", 2), 2).context()
    networks = []
    for backend, path in (("onnx", onnx_path), ("torch", checkpoint)):
        planner = make("pilot", checkpoint=str(path), backend=backend)
        planner.reset(context)
        networks.append(planner.network)
    outcomes = []
    for network in networks:
        try:
            outcomes.append(network.step(depth, velocity, goal))
        except RuntimeInputError as err:
            outcomes.append(str(err))
    assert [isinstance(o, str) for o in outcomes] == [refused, refused], outcomes
    if refused:
        assert outcomes[0] == outcomes[1]  # the same one line
    else:
        np.testing.assert_allclose(outcomes[0], outcomes[1], atol=1e-4)
        assert networks[0].last_nonfinite_pixels == networks[1].last_nonfinite_pixels


def test_broken_metadata_is_a_runtime_input_error(exported, tmp_path):
    import onnx

    graph = onnx.load(str(exported[1]))
    for entry in graph.metadata_props:
        if entry.key == "policy_config":
            entry.value = "{not json"
    onnx.save(graph, str(tmp_path / "broken.onnx"))
    with pytest.raises(RuntimeInputError, match="broken policy_config metadata"):
        Runtime(tmp_path / "broken.onnx")
