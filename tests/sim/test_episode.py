import dataclasses

import numpy as np
import pytest

from pilot.planners import Observation, Plan, Planner, make
from pilot.sim import Episode, EpisodeConfig, EpisodeLog, run_episode
from pilot.world import Arena, Cylinder, make_arena
from pilot.world.arenas import LAYOUTS

FAST = EpisodeConfig(depth_height=16, depth_width=28)


def scene(platform="quadrotor", obstacles=(), start=None, goal=None) -> Arena:
    lay = LAYOUTS[platform]
    start = start if start is not None else [lay.start_x, 0.0, lay.altitude]
    goal = goal if goal is not None else [lay.goal_x, 0.0, lay.altitude]
    return Arena(platform, "hand", 0, start, goal, lay.bounds, list(obstacles))


class Command(Planner):
    """Holds one world-frame velocity."""

    name = "command"

    def __init__(self, velocity):
        self.velocity = np.asarray(velocity, float)

    def plan(self, observation, privileged=None):
        return Plan(velocity_command_w=self.velocity)


def test_straight_succeeds_in_an_empty_arena_with_tl_near_the_distance():
    arena = scene(goal=[20.0, 1.0, 1.5])
    log = run_episode(make("straight"), arena, seed=0, config=FAST)
    assert log.outcome == "success"
    distance = np.linalg.norm(arena.goal - arena.start)
    # success triggers 0.5 m before the goal
    assert log.path_length_m == pytest.approx(distance - 0.5, abs=0.15)
    assert np.linalg.norm(log.position[-1] - arena.goal) <= 0.5
    assert log.min_clearance_m == np.inf


def test_straight_crashes_into_a_cylinder_on_the_line():
    pole = Cylinder((10.0, 0.0, 2.0), (0, 0, 1), 0.3, 4.0)
    log = run_episode(make("straight"), scene(obstacles=[pole]), seed=0, config=FAST)
    assert log.outcome == "collision"
    assert log.clearance[-1] < 0.15 <= log.clearance[-2]
    assert log.position[-1, 0] == pytest.approx(10.0 - 0.3 - 0.15, abs=0.05)


def test_fixed_wing_straight_succeeds_and_holds_its_altitude():
    log = run_episode(make("straight"), scene("fixedwing"), seed=0, config=FAST)
    assert log.outcome == "success"
    np.testing.assert_array_equal(log.position[:, 2], 10.0)
    assert np.linalg.norm(log.velocity, axis=1).min() >= 8.0 - 1e-9


def test_timeout_and_out_of_bounds():
    hover = run_episode(Command([0.0, 0.0, 0.0]), scene(), seed=0, config=FAST)
    assert hover.outcome == "timeout"
    assert hover.t[-1] == pytest.approx(2.5 * 20.0 / 3.0, abs=0.01)
    climb = run_episode(Command([0.0, 0.0, 1.0]), scene(), seed=0, config=FAST)
    assert climb.outcome == "out_of_bounds"
    assert climb.position[-1, 2] > 3.0


def test_same_seed_replays_exactly_and_seeds_drive_the_noise():
    arena = make_arena("quadrotor", "sparse", 3)
    a = run_episode(make("straight"), arena, seed=5, config=FAST)
    b = run_episode(make("straight"), arena, seed=5, config=FAST)
    for name in ("t", "position", "velocity", "acceleration", "acceleration_cmd", "yaw",
                 "clearance", "plan_index"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    first = [Episode(arena, s, config=FAST).reset().depth_m for s in (5, 5, 6)]
    np.testing.assert_array_equal(first[0], first[1])
    assert not np.array_equal(first[0], first[2])


def test_observation_holds_only_sensor_data_with_a_padded_history():
    arena = make_arena("quadrotor", "dense", 0)
    episode = Episode(arena, 0, config=FAST)
    obs = episode.reset()
    assert {f.name for f in dataclasses.fields(Observation)} == {
        "time_s", "depth_m", "velocity_b", "acceleration_b", "goal_b", "position_w",
        "rotation_wb"}
    assert obs.depth_m.shape == (10, 16, 28) and obs.depth_m.dtype == np.float32
    assert all(np.array_equal(obs.depth_m[0], frame) for frame in obs.depth_m)
    # the goal is straight ahead in the body frame at the start
    np.testing.assert_allclose(obs.goal_direction_b, [1, 0, 0], atol=1e-9)
    nxt = episode.advance(Plan(velocity_command_w=np.array([1.0, 0, 0])))
    assert nxt.time_s == pytest.approx(0.1)
    np.testing.assert_array_equal(nxt.depth_m[:-1], obs.depth_m[1:])


def test_velocity_command_becomes_an_exact_constant_velocity_plan():
    log = run_episode(Command([1.0, 0.0, 0.0]), scene(), seed=0, config=FAST)
    planned = log.acceleration_cmd
    np.testing.assert_allclose(planned, 0.0, atol=1e-9)


def test_log_round_trips_through_npz(tmp_path):
    log = run_episode(make("straight"), make_arena("quadrotor", "sparse", 1), 1, config=FAST)
    log.planner = "straight"
    log.record_plan(0, Plan(velocity_command_w=np.zeros(3),
                            info={"events": ["replan_attempt", "replan_failed",
                                             "replan_attempt"]}))
    assert log.events == {"replan_attempt": 2, "replan_failed": 1}
    again = EpisodeLog.load_npz(log.save_npz(tmp_path / "1.npz"))
    assert again.summary() == log.summary() and again.events == log.events
    np.testing.assert_array_equal(again.position, log.position)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable episode log"):
        EpisodeLog.load_npz(tmp_path / "bad.npz")


def test_bad_setups_are_refused():
    with pytest.raises(ValueError, match="not divisible"):
        Episode(scene(), 0, config=EpisodeConfig(planning_hz=7))
    with pytest.raises(ValueError, match="fixedwing arena"):
        Episode(scene("fixedwing"), 0, platform="quadrotor")
    episode = Episode(scene(), 0, config=FAST)
    episode.reset()
    with pytest.raises(ValueError, match="3 finite numbers"):
        episode.advance(Plan(velocity_command_w=np.array([np.nan, 0, 0])))
    with pytest.raises(ValueError, match="exactly one"):
        Plan()
    with pytest.raises(ValueError, match="unknown planner 'rrt-star'; choose one of: straight"):
        make("rrt-star")
    with pytest.raises(ValueError, match="no option"):
        make("straight", speed=2)


def test_the_log_counts_what_planners_report(tmp_path):
    class Counting(Planner):
        name = "counting"

        def plan(self, observation, privileged=None):
            return Plan(velocity_command_w=np.array([3.0, 0.0, 0.0]),
                        info={"nonfinite_pixels": 2, "fallback": True})

    log = run_episode(Counting(), make_arena("quadrotor", "sparse", 0), 0)
    plans = len(log.plan_index)
    assert log.summary()["nonfinite_pixels"] == 2 * plans
    assert log.summary()["fallbacks"] == plans
    again = EpisodeLog.load_npz(log.save_npz(tmp_path / "log.npz"))
    assert again.nonfinite_pixels == 2 * plans


def test_a_fixed_wing_plan_below_the_stall_speed_is_counted_and_clipped():
    from pilot.eval.metrics import summarize

    arena = make_arena("fixedwing", "sparse", 1000)
    slow = run_episode(make("straight", speed_fraction=0.5), arena, 1000, "fixedwing")
    fast = run_episode(make("straight"), arena, 1000, "fixedwing")
    assert slow.min_speed == 8.0 and slow.under_speed_command_share == 1.0  # 6 m/s asked
    assert slow.under_speed_share == 0.0  # the aircraft holds its band: ≥ 8 m/s flown
    assert fast.under_speed_command_share == 0.0
    assert summarize([slow, fast])["under_speed_cmd_pct"] == 50.0
    quad = run_episode(make("straight"), make_arena("quadrotor", "sparse", 1000), 1000)
    assert quad.under_speed_share is None and summarize([quad])["under_speed_pct"] is None


def test_the_rigid_kernel_flies_what_the_step_by_step_loop_flies(monkeypatch):
    """A whole trial through pilot.sim.flight equals the Python loop over Quadrotor.step,
    array for array: both run the same step, yaw rule, SDF and judge."""
    arena = make_arena("quadrotor", "dense", 3)
    fast = run_episode(make("expert"), arena, 3)
    setup = Episode.__init__

    def step_by_step(self, *args, **kwargs):
        setup(self, *args, **kwargs)
        self._rigid = False

    monkeypatch.setattr(Episode, "__init__", step_by_step)
    slow = run_episode(make("expert"), arena, 3)
    assert fast.outcome == slow.outcome and len(fast.t) == len(slow.t) > 100
    for name in ("t", "position", "velocity", "acceleration", "acceleration_cmd", "yaw",
                 "clearance"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)


def test_the_flight_kernels_clearance_is_the_arenas_sdf_among_tilted_boxes():
    """Every logged clearance is the arena's exact SDF at the logged position, in a scene of
    boxes of every orientation (the kernel inlines the world's SDF; a numba cache compiled
    against an older primitive layout would fail here)."""
    arena = make_arena("quadrotor", "grammar", 1022)
    assert any(getattr(o, "roll", 0.0) != 0.0 for o in arena.obstacles)
    log = run_episode(make("expert"), arena, 1022)
    np.testing.assert_array_equal(log.clearance[1:], arena.sdf(log.position[1:]))
