"""The student's depth guard: its nearest-point kernel against brute force, the repair QP's
half-spaces, the guard's cases (a plan through an observed wall, a free plan, a blind
frame) and its clearance on a recorded flight, recomputed from the observations alone."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pilot.errors import ConfigError
from pilot.geometry.bezier import PiecewiseBezier
from pilot.planners import make
from pilot.planners.base import Observation
from pilot.planners.guard import (
    GUARD_FRAMES,
    GUARD_STRIDE,
    TOLERANCE_M,
    DepthGuard,
    guard_times,
    nearest_points,
)
from pilot.planners.limits import DynamicProjection
from pilot.sensors.depth import DepthCamera
from pilot.sim import Episode
from pilot.sim.episode import run_episode
from pilot.world import Arena, Bounds, Box, make_arena

SHAPE = (64, 112)
MARGIN_M = 0.1


def brute_nearest(samples, points):
    valid = points[~np.isnan(points).any(axis=1)]
    d = np.linalg.norm(samples[:, None] - valid[None], axis=2)
    return d.min(axis=1), valid[d.argmin(axis=1)]


@pytest.mark.parametrize("seed", range(4))
def test_the_nearest_point_kernel_equals_brute_force_and_skips_invalid_rows(seed):
    rng = np.random.default_rng(seed)
    samples = rng.uniform(-2, 2, (30, 3))
    points = rng.uniform(-4, 4, (2000, 3))
    points[rng.random(2000) < 0.3] = np.nan
    distance, index = nearest_points(samples, points, 10.0)
    expected, nearest = brute_nearest(samples, points)
    np.testing.assert_allclose(distance, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(points[index], nearest)
    # beyond reach of the samples' box, no point is reported
    far, none = nearest_points(samples, points + 100.0, 1.0)
    assert np.all(np.isinf(far)) and np.all(none == -1)


def wall_episode(obstacles) -> Episode:
    """Hovering at (0, 0, 1.5), facing +x toward the goal, with ``obstacles`` around."""
    arena = Arena("quadrotor", "guard-test", 0, np.array([0.0, 0.0, 1.5]),
                  np.array([12.0, 0.0, 1.5]), Bounds((-2, 14), (-6, 6), (0, 4)), obstacles)
    return Episode(arena, 0)


def guard_for(episode: Episode) -> tuple[DepthGuard, DynamicProjection]:
    context = episode.context()
    projection = DynamicProjection(context.basis, context.max_speed, context.max_acceleration,
                                   guard_times=guard_times(context.basis.horizon))
    return DepthGuard(context, projection, SHAPE, MARGIN_M), projection


def straight_plan(basis, position, speed):
    """Control points of a line along +x at ``speed`` (m/s) from ``position``."""
    times = (np.arange(basis.num_segments)[:, None]
             + np.arange(basis.degree + 1)[None] / basis.degree) * basis.segment_duration
    return position + np.stack([speed * times, 0 * times, 0 * times], axis=-1)


@dataclasses.dataclass
class Step:
    """One guarded step: the network's plan, its projection, what the guard flies."""

    episode: Episode
    observation: Observation
    guard: DepthGuard
    v0: np.ndarray
    projected: np.ndarray
    plan: np.ndarray
    events: list[str]


def guarded_step(obstacles, speed, plan_speed, depth_fill=None) -> Step:
    """The first step of :func:`wall_episode`, the vehicle at ``speed`` (m/s) along +x and
    the network planning a line at ``plan_speed``; ``depth_fill``: every pixel that value."""
    episode = wall_episode(obstacles)
    observation = episode.reset()
    if depth_fill is not None:
        observation = dataclasses.replace(
            observation, depth_m=np.full_like(observation.depth_m, depth_fill))
    guard, projection = guard_for(episode)
    p0, v0, a0 = observation.position_w, np.array([speed, 0.0, 0.0]), np.zeros(3)
    network = straight_plan(episode.context().basis, p0, plan_speed)
    projected = projection.project(network, p0, v0, a0)
    plan, events = guard.apply(network, projected, observation, v0, a0)
    return Step(episode, observation, guard, v0, projected, plan, events)


def test_a_plan_through_an_observed_wall_is_repaired_or_braked_clear_of_it():
    wall = Box(np.array([2.0, 0.0, 1.5]), np.array([0.2, 8.0, 3.0]))
    step = guarded_step([wall], 2.0, 3.0)
    assert step.guard.clearances(step.projected)[1].min() < 0.05  # it flew into the wall
    assert step.events and step.events[0] in ("guard_repair", "guard_brake")
    samples, clearance, _ = step.guard.clearances(step.plan)
    assert (clearance.min() >= step.guard.required_m - TOLERANCE_M
            or "guard_short" in step.events)
    # against the privileged geometry: the flown plan keeps off the wall itself
    assert step.episode.arena.sdf(samples).min() > step.episode.context().vehicle_radius_m


def test_a_free_plan_comes_back_unchanged():
    post = Box(np.array([2.5, 1.0, 1.5]), np.array([0.3, 0.3, 3.0]))  # seen, beside the way
    step = guarded_step([post], 1.0, 1.5)
    assert step.events == [] and step.plan is step.projected
    assert np.isfinite(step.guard.clearances(step.plan)[1]).any()  # the post was measured


@pytest.mark.parametrize("blind", [0.0, np.nan])
def test_a_frame_without_depth_brakes_instead_of_failing(blind):
    step = guarded_step([], 2.0, 3.0, depth_fill=blind)
    assert step.events == ["guard_brake"]
    context = step.episode.context()
    trajectory = PiecewiseBezier(step.plan, context.basis.segment_duration)
    np.testing.assert_allclose(trajectory.velocity(0.0), step.v0, atol=1e-2)
    assert np.linalg.norm(trajectory.velocity(context.basis.horizon)) < 0.1
    # it stops within v² / (2 a_max) (and the fit's give)
    travelled = trajectory.position(context.basis.horizon)[0] - step.observation.position_w[0]
    assert travelled <= 2.0**2 / (2 * context.max_acceleration) + 0.1


def test_a_frame_of_no_returns_is_open_space_not_blindness():
    step = guarded_step([], 1.0, 1.5)  # nothing within the camera's range
    depth = step.observation.depth_m[-1]
    assert np.all(depth >= 7.0 - 1e-6) or np.mean(depth == 0) < 0.05
    assert step.plan is step.projected and step.events == []


def test_the_repair_keeps_its_halfspaces_within_the_limits():
    episode = wall_episode([])
    context = episode.context()
    _, projection = guard_for(episode)
    p0, v0, a0 = np.array([0.0, 0.0, 1.5]), np.array([1.0, 0.0, 0.0]), np.zeros(3)
    network = straight_plan(context.basis, p0, 2.0)
    J = len(projection.guard_sampling)
    normals = np.zeros((J, 3))
    normals[J // 2:] = [0.0, 1.0, 0.0]  # the second half of the horizon at y ≥ 0.3
    offsets = np.full(J, 0.3)
    repaired = projection.repair(network, p0, v0, a0, normals, offsets)
    samples = projection.guard_sampling @ repaired.reshape(-1, 3)
    assert np.all(samples[J // 2:, 1] >= 0.3 - 2e-3)
    trajectory = PiecewiseBezier(repaired, context.basis.segment_duration)
    times = np.linspace(0, context.basis.horizon, 200)
    assert np.linalg.norm(trajectory.velocity(times), axis=1).max() <= context.max_speed + 0.05
    assert (np.linalg.norm(trajectory.acceleration(times), axis=1).max()
            <= context.max_acceleration + 0.05)
    # the rows are inactive again: the next projection keeps to y = 0 as the network's plan
    # does, as one without the rows does within OSQP's tolerance (1e-3, relative to metres)
    plain = DynamicProjection(context.basis, context.max_speed, context.max_acceleration)
    after = projection.project(network, p0, v0, a0)
    assert np.abs(after[..., 1]).max() < 1e-2
    np.testing.assert_allclose(after, plain.project(network, p0, v0, a0), atol=1e-2)


def test_the_guard_needs_the_limits_and_a_vehicle_that_can_stop():
    with pytest.raises(ConfigError, match="limits=true"):
        make("pilot", guard=True, limits=False)
    planner = make("pilot", guard=True, checkpoint=None)
    episode = Episode(make_arena("fixedwing", "sparse", 0), 0)
    with pytest.raises(ConfigError, match="brake"):
        planner.reset(episode.context())


class Recorder:
    """Passes the guarded student's plans through and keeps each step's."""

    def __init__(self, planner):
        self.planner, self.steps = planner, []
        self.name, self.needs_privileged = planner.name, False

    def reset(self, context):
        self.planner.reset(context)
        self.context = context

    def plan(self, observation, privileged=None):
        plan = self.planner.plan(observation)
        self.steps.append((observation, plan))
        return plan


def test_every_plan_the_guard_passes_keeps_its_clearance_from_the_observed_points():
    """Recomputed from the recorded observations alone (their frames unprojected here, the
    nearest points by brute force), not from the guard's ring or kernel."""
    recorder = Recorder(make("pilot", guard=True))
    log = run_episode(recorder, make_arena("quadrotor", "dense", 1003), 1003)
    camera = DepthCamera.for_platform("quadrotor", height=SHAPE[0], width=SHAPE[1])
    basis = recorder.context.basis
    required = recorder.context.vehicle_radius_m + MARGIN_M
    times = guard_times(basis.horizon)
    frames = []
    checked = 0
    for observation, plan in recorder.steps:
        frame = camera.unproject(observation.depth_m[-1], observation.position_w,
                                 observation.rotation_wb, GUARD_STRIDE)
        frames = [*frames, frame][-GUARD_FRAMES:]
        events = plan.info.get("events", [])
        if "guard_short" in events:
            continue
        points = np.concatenate(frames)
        if np.isnan(points).all():
            continue
        here, _ = brute_nearest(observation.position_w[None], points)
        need = min(required, here[0])
        clearance, _ = brute_nearest(plan.trajectory.position(times), points)
        assert clearance.min() >= need - TOLERANCE_M - 1e-9, (observation.time_s, events)
        checked += 1
    assert checked > 0.9 * len(recorder.steps)
    assert sum(log.events.get(e, 0) for e in ("guard_repair", "guard_brake")) == sum(
        e in ("guard_repair", "guard_brake") for _, p in recorder.steps
        for e in p.info.get("events", []))
