"""The student planner: streaming equals recomputation on both backends, bad depth, bad
checkpoints; PILOT-A's acceleration integration and its world-frame plans."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from pilot.deploy.runtime import Runtime
from pilot.errors import PilotError
from pilot.planners import make
from pilot.planners.student import PilotA, TorchStep, integrate_accelerations
from pilot.policy.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from pilot.policy.config import PolicyConfig
from pilot.policy.model import PilotPolicy
from pilot.sim import Episode, EpisodeConfig, run_episode
from pilot.world import make_arena

TINY = {"encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}
BACKENDS = ("torch", "onnx")
#: onnxruntime against eager torch (the export folds the normalisation into the weights)
ATOL = {"torch": 1e-5, "onnx": 1e-4}


@pytest.fixture
def checkpoint(tmp_path):
    torch.manual_seed(0)
    model = PilotPolicy(PolicyConfig.from_variant("pilot", **TINY))
    return save_checkpoint(model, tmp_path / "m.safetensors")


def full_recomputation(model: PilotPolicy, frames, velocities, goal_h) -> np.ndarray:
    """The eager model on the last k steps, the first one repeated before them as the
    episode pads its history."""
    k = model.config.history
    window = ([0] * k + list(range(len(frames))))[-k:]
    with torch.no_grad():
        out = model(torch.tensor(np.stack([frames[i] for i in window]))[None],
                    torch.tensor(np.stack([velocities[i] for i in window]),
                                 dtype=torch.float32)[None],
                    torch.tensor(goal_h, dtype=torch.float32)[None])
    return out[0].numpy().astype(float)


@pytest.mark.parametrize("backend", BACKENDS)
def test_streaming_equals_the_full_recomputation(checkpoint, backend):
    planner = make("pilot", checkpoint=str(checkpoint), backend=backend)
    assert isinstance(planner.network, TorchStep if backend == "torch" else Runtime)
    model, _ = load_checkpoint(checkpoint)  # independent of the planner's copy
    flyer = make("straight")  # flies the episode; the student only streams
    episode = Episode(make_arena("quadrotor", "dense", 3), 3)
    observation = episode.reset()
    planner.reset(episode.context())
    flyer.reset(episode.context())
    frames, velocities = [], []
    for _ in range(13):  # past the history length (10): the ring buffer wraps
        streamed = planner.network.step(observation.depth_m[-1], observation.velocity_h,
                                        observation.goal_h)
        frames.append(observation.depth_m[-1])
        velocities.append(observation.velocity_h)
        full = full_recomputation(model, frames, velocities, observation.goal_h)
        np.testing.assert_allclose(streamed, full, atol=ATOL[backend])
        observation = episode.advance(flyer.plan(observation))
        assert observation is not None
    # reset starts a new flight: the buffer is refilled from the next frame alone
    planner.reset(episode.context())
    streamed = planner.network.step(observation.depth_m[-1], observation.velocity_h,
                                    observation.goal_h)
    full = full_recomputation(model, [observation.depth_m[-1]], [observation.velocity_h],
                              observation.goal_h)
    np.testing.assert_allclose(streamed, full, atol=ATOL[backend])


@pytest.mark.parametrize("backend", BACKENDS)
def test_nonfinite_depth_is_read_as_max_range_and_counted(checkpoint, backend):
    planner = make("pilot", checkpoint=str(checkpoint), backend=backend)
    episode = Episode(make_arena("quadrotor", "sparse", 0), 0)
    observation = episode.reset()
    planner.reset(episode.context())
    depth = observation.depth_m[-1].copy()
    depth[:4, :5] = np.nan
    depth[10, 10] = np.inf
    depth[11, 11] = -np.inf
    out = planner.network.step(depth, observation.velocity_h, observation.goal_h)
    assert planner.network.last_nonfinite_pixels == 22 and np.all(np.isfinite(out))
    planner.reset(episode.context())
    clean = depth.copy()
    clean[~np.isfinite(clean)] = planner.config["max_depth_m"]
    reference = planner.network.step(clean, observation.velocity_h, observation.goal_h)
    assert planner.network.last_nonfinite_pixels == 0
    np.testing.assert_allclose(out, reference, atol=1e-6)
    # the plan reports the count of its own step
    planner.reset(episode.context())
    observation = dataclasses.replace(observation, depth_m=np.stack([depth] * 10))
    assert planner.plan(observation).info == {"nonfinite_pixels": 22}


def test_a_flight_reports_its_plans_in_the_world_frame(checkpoint):
    log = run_episode(make("pilot", checkpoint=str(checkpoint)),
                      make_arena("quadrotor", "sparse", 1), 1)
    assert log.outcome is not None and len(log.plan_index) > 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_bad_checkpoints_are_one_clear_error(checkpoint, tmp_path, backend):
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        make("pilot", checkpoint=str(tmp_path / "missing.safetensors"), backend=backend)
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable"):
        make("pilot", checkpoint=str(junk), backend=backend)
    with pytest.raises(CheckpointError, match="no shipped model for the fixedwing"):
        make("pilot-a", backend=backend).reset(
            Episode(make_arena("fixedwing", "sparse", 0), 0).context())
    # a checkpoint of another variant: one line naming the file and both variants
    with pytest.raises(CheckpointError) as excinfo:
        make("pilot-a", checkpoint=str(checkpoint), backend=backend)
    message = str(excinfo.value)
    assert str(checkpoint) in message and "'pilot'" in message and "'pilot-a'" in message
    assert "\n" not in message
    planner = make("pilot", checkpoint=str(checkpoint), backend=backend)
    wrong = Episode(make_arena("quadrotor", "sparse", 0), 0,
                    config=EpisodeConfig(depth_height=32, depth_width=56))
    observation = wrong.reset()
    planner.reset(wrong.context())
    with pytest.raises(PilotError, match=r"64\D+112"):  # the resolution it takes
        planner.plan(observation)


def test_each_backend_takes_its_own_file_and_onnx_exports_safetensors_for_a_while(
        checkpoint, tmp_path):
    import gc

    from pilot.deploy.export import export_onnx

    onnx = export_onnx(checkpoint, tmp_path / "m.onnx")
    assert make("pilot", checkpoint=str(onnx)).network.path == onnx  # onnx: as it is
    with pytest.raises(CheckpointError, match=r"needs a \.safetensors checkpoint"):
        make("pilot", checkpoint=str(onnx), backend="torch")
    with pytest.raises(CheckpointError, match="a 'pilot' model, not 'pilot-h5'") as excinfo:
        make("pilot-h5", checkpoint=str(onnx))  # an export of another variant
    assert str(onnx) in str(excinfo.value)
    # a .safetensors on onnx: exported to a temporary file that lives as long as the planner
    planner = make("pilot", checkpoint=str(checkpoint))
    exported = planner.network.path
    assert exported.suffix == ".onnx" and exported.is_file()
    assert exported.parent != checkpoint.parent and planner.checkpoint == str(checkpoint)
    del planner
    gc.collect()
    assert not exported.exists()


# --- PILOT-A: accelerations integrated to a plan -----------------------------------------
def integrate_finely(p0, v0, a, dt, times, substeps=400):
    """Sequential exact-per-substep integration of the piecewise-constant a[i] (the last
    one held), an independent reference for integrate_accelerations."""
    h = dt / substeps
    t_end = max(float(np.max(times)), len(a) * dt)
    steps = int(np.ceil(t_end / h)) + 1
    p, v = np.array(p0, float), np.array(v0, float)
    out = np.empty((steps + 1, len(p)))
    for j in range(steps + 1):
        out[j] = p
        acc = a[min(j // substeps, len(a) - 1)]
        p = p + v * h + 0.5 * acc * h * h
        v = v + acc * h
    grid = np.arange(steps + 1) * h
    return np.stack([np.interp(times, grid, out[:, d]) for d in range(len(p))], axis=1)


def test_constant_acceleration_integrates_to_the_parabola():
    rng = np.random.default_rng(1)
    p0, v0, a = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    times = np.linspace(0.0, 2.0, 41)  # past H Δt = 1.5 s: the last acceleration holds
    got = integrate_accelerations(p0, v0, np.tile(a, (15, 1)), 0.1, times)
    expected = p0 + v0 * times[:, None] + 0.5 * a * times[:, None] ** 2
    np.testing.assert_allclose(got, expected, atol=1e-12)


@pytest.mark.parametrize("n", [2, 3])
def test_piecewise_constant_accelerations_match_a_fine_integration(n):
    rng = np.random.default_rng(n)
    p0, v0 = rng.normal(size=n), rng.normal(size=n)
    a = rng.normal(size=(15, n)) * 3
    dt = 0.1
    times = np.concatenate([np.linspace(0.0, 1.8, 97), np.arange(16) * dt])  # + boundaries
    got = integrate_accelerations(p0, v0, a, dt, times)
    np.testing.assert_allclose(got, integrate_finely(p0, v0, a, dt, times), atol=1e-6)
    assert got.shape == (len(times), n)
    np.testing.assert_array_equal(got[times == 0.0], p0[None].repeat((times == 0).sum(), 0))
    # the velocity implied by the positions: v0 + Σ a Δt over the elapsed intervals
    eps = 1e-6
    t = np.array([0.05, 0.55, 1.25])
    velocity = (integrate_accelerations(p0, v0, a, dt, t + eps)
                - integrate_accelerations(p0, v0, a, dt, t - eps)) / (2 * eps)
    expected = v0 + np.stack([a[:int(x / dt)].sum(0) * dt + a[int(x / dt)] * (x % dt)
                              for x in t])
    np.testing.assert_allclose(velocity, expected, atol=1e-5)


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


YAW = 0.8
#: a tilted vehicle: the heading frame drops the roll and pitch and keeps the yaw
ROTATION_WB = rot_z(YAW) @ rot_y(0.1) @ rot_x(-0.15)
#: accelerations (m/s², heading frame) constant over each 0.5 s Bézier segment: their
#: piecewise-quadratic positions lie in the plan's space, so the fit is exact
SEGMENT_PROFILE = np.array([[1.5, 0.4, -0.3], [-0.5, 1.0, 0.6], [0.8, -1.2, 0.2]]
                           ).repeat(5, axis=0)


def pilot_a_checkpoint(path, profile: np.ndarray | None) -> str:
    """An untrained PILOT-A; with ``profile`` its output is the profile plus 10⁻³ × the raw
    network (the target statistics: mean = profile, std = 10⁻³)."""
    torch.manual_seed(0)
    model = PilotPolicy(PolicyConfig.from_variant("pilot-a", **TINY))
    if profile is not None:
        model.set_target_statistics(profile, np.full(profile.shape, 1e-3))
    return str(save_checkpoint(model, path))


def tilted_observation(episode: Episode):
    observation = episode.reset()
    velocity_w = np.array([1.2, -0.4, 0.3])
    return dataclasses.replace(observation, rotation_wb=ROTATION_WB,
                               velocity_b=ROTATION_WB.T @ velocity_w,
                               position_w=np.array([1.0, 2.0, 1.5]))


def first_output(checkpoint: str, observation) -> np.ndarray:
    """The eager network's output on the first step (the padded window), heading frame."""
    model, _ = load_checkpoint(checkpoint)
    return full_recomputation(model, [observation.depth_m[-1]], [observation.velocity_h],
                              observation.goal_h)


@pytest.mark.parametrize("backend", BACKENDS)
def test_pilot_a_plans_the_networks_accelerations_rotated_to_the_world(tmp_path, backend):
    checkpoint = pilot_a_checkpoint(tmp_path / "a.safetensors", SEGMENT_PROFILE)
    planner = make("pilot-a", checkpoint=checkpoint, backend=backend, limits=False)
    assert isinstance(planner, PilotA) and planner.config["target"] == "acceleration"
    episode = Episode(make_arena("quadrotor", "sparse", 2), 2)
    observation = tilted_observation(episode)
    planner.reset(episode.context())
    plan = planner.plan(observation)
    output_h = first_output(checkpoint, observation)
    assert output_h.shape == (15, 3)
    np.testing.assert_allclose(output_h, SEGMENT_PROFILE, atol=0.01)  # the fixture's intent
    accelerations_w = output_h @ rot_z(YAW).T  # heading → world: the yaw alone
    trajectory = plan.trajectory
    dt = 0.1
    times = np.linspace(0.0, 1.5, 151)[:-1] + 1e-9
    interval = np.minimum((times / dt).astype(int), 14)
    # the fit is exact but for the network's 10⁻³ wiggle around the profile
    np.testing.assert_allclose(trajectory.acceleration(times), accelerations_w[interval],
                               atol=5e-3)
    np.testing.assert_allclose(trajectory.position(0.0), observation.position_w, atol=1e-12)
    np.testing.assert_allclose(trajectory.velocity(0.0), observation.velocity_w, atol=1e-3)
    reference = integrate_finely(observation.position_w, observation.velocity_w,
                                 accelerations_w, dt, times)
    np.testing.assert_allclose(trajectory.position(times), reference, atol=1e-4)
    # a rotation by the body's full attitude instead would be far off
    wrong = output_h @ ROTATION_WB.T
    assert np.abs(trajectory.acceleration(times) - wrong[interval]).max() > 0.1


def test_pilot_a_backends_agree_and_fit_any_output_within_the_fit_error(tmp_path):
    """An untrained network's output (no profile): each interval's acceleration changes, so
    the plan can only approximate it; its positions match the integrated accelerations."""
    checkpoint = pilot_a_checkpoint(tmp_path / "a.safetensors", None)
    episode = Episode(make_arena("quadrotor", "sparse", 2), 2)
    observation = tilted_observation(episode)
    output_h = first_output(checkpoint, observation)
    accelerations_w = output_h @ rot_z(YAW).T
    times = np.linspace(0.0, 1.5, 301)
    reference = integrate_finely(observation.position_w, observation.velocity_w,
                                 accelerations_w, 0.1, times)
    positions = {}
    for backend in BACKENDS:
        planner = make("pilot-a", checkpoint=checkpoint, backend=backend, limits=False)
        planner.reset(episode.context())
        positions[backend] = planner.plan(observation).trajectory.position(times)
    np.testing.assert_allclose(positions["onnx"], positions["torch"], atol=1e-5)
    # the least-squares fit's error is ~2·10⁻⁴ m here: well under what the accelerations
    # move the vehicle (~0.04 m over the horizon) or a heading mistake would shift it
    displacement = reference - (observation.position_w
                                + observation.velocity_w * times[:, None])
    assert np.abs(displacement).max() > 0.02
    np.testing.assert_allclose(positions["torch"], reference, atol=1e-3)
    unrotated = integrate_finely(observation.position_w, observation.velocity_w, output_h,
                                 0.1, times)
    assert np.abs(positions["torch"] - unrotated).max() > 5e-3
