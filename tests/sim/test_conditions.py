"""pilot.sim.conditions in the episode loop: every condition off (or at zero strength) is
today's trial byte for byte; each one on replays from its seed; the wind pushes each vehicle
the stated way; odometry drift has its stated statistics and truth still judges; a plan
takes effect exactly its latency after its observation; lost frames repeat the last one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pilot.errors import ConfigError
from pilot.geometry.bezier import PiecewiseBezier, fit_positions
from pilot.planners import make as make_planner
from pilot.planners.base import Plan
from pilot.sim.conditions import DRIFT_REFERENCE_M, Conditions, Disturbances
from pilot.sim.episode import Episode, run_episode
from pilot.vehicles import Reference, make_vehicle
from pilot.vehicles.quadrotor import WIND_DRAG_PER_S
from pilot.world import make_arena

ARRAYS = ("t", "position", "velocity", "acceleration", "acceleration_cmd", "yaw", "clearance")


def same_logs(a, b) -> bool:
    return a.outcome == b.outcome and all(np.array_equal(getattr(a, k), getattr(b, k))
                                          for k in ARRAYS)


def fly(conditions=None, seed=3, arena="sparse", platform="quadrotor", planner="straight"):
    return run_episode(make_planner(planner), make_arena(platform, arena, seed), seed,
                       platform, conditions=conditions)


@pytest.mark.parametrize("seed", [3, 8])
@pytest.mark.parametrize("platform,arena,planner", [
    ("quadrotor", "sparse", "pilot"), ("quadrotor", "narrow_gap", "pilot"),
    ("quadrotor", "cube", "expert"), ("fixedwing", "dense", "straight")])
def test_calm_and_zero_strength_conditions_are_todays_trial(platform, arena, planner, seed):
    calm = fly(None, seed, arena, platform, planner)
    zero = Conditions(wind_mps=0, wind_heading_deg=30.0, turbulence=True, gust_s=2.0)
    for conditions in (Conditions(), zero):
        assert same_logs(calm, fly(conditions, seed, arena, platform, planner))


@pytest.mark.parametrize("conditions,planner", [
    (Conditions(wind_mps=4, turbulence=True, gust_mps=2), "straight"),
    (Conditions(drift_pct=3, yaw_drift_deg=2, odometry_noise_m=0.05, odometry_noise_mps=0.1),
     "straight"),
    (Conditions(latency_s=0.07), "straight"),
    (Conditions(dropout_scale=10, depth_noise_scale=3, frame_drop=0.3), "pilot")])
def test_each_condition_changes_the_trial_and_replays_from_its_seed(conditions, planner):
    calm, first = fly(planner=planner), fly(conditions, planner=planner)
    assert same_logs(first, fly(conditions, planner=planner))
    assert not same_logs(calm, first)
    assert not same_logs(first, fly(conditions, seed=4, planner=planner))


def test_steady_wind_pushes_the_hovering_quadrotor_downwind_by_its_drag():
    """A quadrotor holding a point in a steady 5 m/s wind along +y settles where the
    tracker's position gain balances the drag: offset = m · D_y · w / k_x."""
    vehicle = make_vehicle("quadrotor")
    vehicle.reset(np.zeros(3), 0.0)
    hold = Reference(np.zeros(3), np.zeros(3), np.zeros(3), np.array([1.0, 0, 0]), 0.0)
    wind = np.array([0.0, 5.0, 0.0])
    for _ in range(4000):  # 20 s
        state = vehicle.step(hold, wind)
    c = vehicle.config
    expected = c.mass_kg * WIND_DRAG_PER_S[1] * 5.0 / vehicle.constants[2]  # KX
    assert state.position_w[1] == pytest.approx(expected, rel=0.02)
    assert abs(state.position_w[0]) < 1e-3


def test_the_fixed_wing_is_carried_by_the_winds_horizontal_part():
    a, b = make_vehicle("fixedwing"), make_vehicle("fixedwing")
    for v in (a, b):
        v.reset(np.array([0.0, 0.0, v.config.altitude_m]), 0.0)
    ref = Reference(np.zeros(3), np.array([12.0, 0, 0]), np.zeros(3), np.array([50.0, 0, 0]),
                    0.0)
    still, windy = a.step(ref), b.step(ref, np.array([0.0, 3.0, 1.0]))
    assert np.allclose(windy.position_w - still.position_w, [0.0, 3.0 * a.dt, 0.0])
    assert np.allclose(windy.velocity_w - still.velocity_w, [0.0, 3.0, 0.0])


def test_drift_has_its_stated_rms_after_ten_metres():
    c = Conditions(drift_pct=2.0, yaw_drift_deg=3.0)
    errors, yaws = [], []
    for seed in range(2000):
        d = Disturbances(c, np.random.default_rng(seed), 0.005, 10.0, 4.0, 1.0)
        for _ in range(50):
            d.drift(DRIFT_REFERENCE_M / 50)
        errors.append(d.position_error_w.copy())
        yaws.append(d.yaw_error)
    rms = math.sqrt(np.mean(np.sum(np.square(errors), axis=1)))
    assert rms == pytest.approx(0.02 * DRIFT_REFERENCE_M, rel=0.05)
    assert math.degrees(math.sqrt(np.mean(np.square(yaws)))) == pytest.approx(3.0, rel=0.05)
    assert np.abs(np.mean(errors, axis=0)).max() < 0.02  # no bias


def test_the_estimate_and_its_inverse_agree():
    c = Conditions(drift_pct=5, yaw_drift_deg=10)
    d = Disturbances(c, np.random.default_rng(1), 0.005, 10.0, 4.0, 1.0)
    d.drift(30.0)
    truth = np.array([2.0, -1.0, 1.5])
    estimate = d.estimate(truth, np.eye(3), np.zeros(3), np.zeros(3))[0]
    assert np.allclose(d.to_true(estimate[None], truth), truth)
    point_e = estimate + np.array([1.0, 0.5, -0.2])  # 1.1 m ahead in the estimate's frame
    point_t = d.to_true(point_e[None], truth)[0]
    assert np.linalg.norm(point_t - truth) == pytest.approx(np.linalg.norm(point_e - estimate))


def started(conditions, planner):
    """A Sparse trial (seed 3) under ``conditions``, reset, with ``planner`` reset for it:
    (episode, planner, first observation)."""
    episode = Episode(make_arena("quadrotor", "sparse", 3), 3, conditions=conditions)
    observation = episode.reset()
    planner.reset(episode.context())
    return episode, planner, observation


def test_with_drift_the_planner_sees_the_estimate_and_truth_judges():
    episode, planner, observation = started(Conditions(drift_pct=10), make_planner("straight"))
    for _ in range(20):
        observation = episode.advance(planner.plan(observation, None))
    true = episode.vehicle.state.position_w
    assert np.linalg.norm(observation.position_w - true) > 0.01
    assert np.allclose(observation.position_w - true, episode.disturbances.position_error_w)
    assert episode.log.position[episode.log.recorded - 1] == pytest.approx(true)


class RampPlanner:
    """Plan i (i = 0, 1, …) accelerates at (0.1 (i + 1), 0, 0) m/s² from where it is seen,
    so the logged acceleration command says which plan is flying."""

    needs_privileged, name = False, "ramp"

    def reset(self, context):
        self.basis, self.count = context.basis, 0

    def plan(self, observation, privileged):
        self.count += 1
        times = np.linspace(0, self.basis.horizon, 40)
        a = 0.1 * self.count
        positions = observation.position_w + np.outer(0.5 * a * times ** 2, [1.0, 0, 0])
        points = fit_positions(self.basis, times, positions)
        return Plan(trajectory=PiecewiseBezier(points, self.basis.segment_duration))


@pytest.mark.parametrize("latency_s", [0.0, 0.035, 0.1, 0.25])
def test_a_plan_takes_effect_exactly_its_latency_after_its_observation(latency_s):
    episode, planner, observation = started(
        Conditions(latency_s=latency_s) if latency_s else None, RampPlanner())
    observed_at = []  # the physics step of each plan's observation
    for _ in range(6):
        observed_at.append(episode._step)
        observation = episode.advance(planner.plan(observation, None))
    log = episode.log
    commanded = log.acceleration_cmd[1:log.recorded, 0]  # row j + 1: physics step j
    delay = round(latency_s / episode.vehicle.dt)
    ticks = max(1, math.ceil(delay / episode.steps_per_plan))
    assert np.diff(observed_at).tolist() == [ticks * episode.steps_per_plan] * 5
    expected = np.zeros(len(commanded))  # before the first plan lands: the start's hover
    for i, step in enumerate(observed_at):
        expected[step + delay:] = 0.1 * (i + 1)
    assert np.allclose(commanded, expected, atol=1e-6)


def test_lost_frames_repeat_the_last_one_and_are_counted():
    episode, planner, observation = started(Conditions(frame_drop=0.5),
                                            make_planner("straight"))
    frames = repeats = 0
    while observation is not None:
        repeats += np.array_equal(observation.depth_m[-1], observation.depth_m[-2])
        observation = episode.advance(planner.plan(observation, None))
        frames += 1
    lost = episode.disturbances.dropped_frames
    assert frames >= 20 and 0.25 * frames <= lost <= 0.75 * frames
    assert repeats >= lost - 1  # the last frame lost ends no observation


def test_bad_conditions_are_one_line():
    from pilot.eval.montecarlo import EvaluateConfig

    with pytest.raises(ConfigError, match="the world has no option 'wind'"):
        EvaluateConfig(planner="straight", world_options={"wind": "3"})
    with pytest.raises(ConfigError, match=r"frame_drop=1\.0 is outside its domain"):
        EvaluateConfig(planner="straight", world_options={"frame_drop": "1"})
    with pytest.raises(ConfigError, match="wind_mps"):
        EvaluateConfig(planner="straight", world_options={"wind_mps": "nan"})
    assert EvaluateConfig(planner="straight", world_options={"wind_mps": "4",
                                                            "turbulence": "true"}
                          ).conditions == Conditions(wind_mps=4.0, turbulence=True)
