import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env

from pilot.planners.student import StudentPlanner
from pilot.sim import EpisodeConfig
from pilot.sim.checks import check_env, straight_ahead
from pilot.sim.env import PilotEnv, action_to_world

SMALL = EpisodeConfig(depth_height=16, depth_width=28)


def plan_times(basis) -> np.ndarray:
    """float[M, m+1] the times (s) of evenly spaced control points (exact for p(t) ∝ t, t²)."""
    return (np.arange(basis.num_segments)[:, None]
            + np.arange(basis.points_per_segment)[None] / basis.degree) * basis.segment_duration


def heading_of(obs) -> np.ndarray:
    """R_wh float[3, 3] from the observation's attitude (yaw of body x), written out here."""
    r = np.asarray(obs["rotation_wb"], dtype=float)
    yaw = np.arctan2(r[1, 0], r[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def tilt_deg(obs) -> float:
    return float(np.degrees(np.arccos(np.clip(obs["rotation_wb"][2, 2], -1.0, 1.0))))


def tilted_quadrotor(seed: int = 4) -> tuple[PilotEnv, dict]:
    """A quadrotor env one step after a hard start (it tilts forward while it speeds up)."""
    env = PilotEnv("quadrotor", "sparse", SMALL)
    env.reset(seed=seed)
    obs, *_ = env.step(straight_ahead(env, 1.5))
    assert tilt_deg(obs) > 10.0  # far from level, or the tests below prove nothing
    return env, obs


@pytest.mark.parametrize("env_id", ["pilot/Quadrotor-v0", "pilot/FixedWing-v0"])
def test_registered_envs_pass_the_checker(env_id):
    env = gym.make(f"pilot.sim.env:{env_id}", config=SMALL)
    check_env(env)  # through gymnasium's wrappers (OrderEnforcing has no physics_hz)
    check_env(env.unwrapped)


@pytest.mark.parametrize("platform", ["quadrotor", "fixedwing"])
@pytest.mark.filterwarnings("ignore:.*Box observation space:UserWarning")
@pytest.mark.filterwarnings("ignore:.*render modes:UserWarning")
def test_envs_pass_gymnasiums_checker(platform):
    gymnasium_check_env(PilotEnv(platform, "sparse", SMALL))


def test_flying_at_the_goal_in_heading_frame_makes_progress():
    env = PilotEnv("quadrotor", "sparse", SMALL)
    _, info = env.reset(seed=4)
    assert info["seed"] == 4
    forward = straight_ahead(env, 1.0)  # 1 m/s along heading x: toward the goal at the start
    _, reward, terminated, truncated, info = env.step(forward)
    assert reward > 0.0 and not terminated and not truncated and info["outcome"] is None


def test_observation_vectors_are_in_the_heading_frame_while_tilted():
    env, obs = tilted_quadrotor()
    state, goal = env.episode.vehicle.state, env.episode.arena.goal
    r_wh = heading_of(obs)
    np.testing.assert_allclose(r_wh @ obs["goal_h"], goal - state.position_w, atol=1e-4)
    np.testing.assert_allclose(r_wh @ obs["velocity_h"], state.velocity_w, atol=1e-4)
    np.testing.assert_allclose(r_wh @ obs["acceleration_h"], state.acceleration_w, atol=1e-3)
    # gravity-aligned: the goal's height above the vehicle whatever the tilt (the body-frame
    # goal of a vehicle pitched by > 10° at ~20 m from it is metres off)
    assert obs["goal_h"][2] == pytest.approx(goal[2] - state.position_w[2], abs=1e-4)
    assert not np.allclose(obs["rotation_wb"].T @ (goal - state.position_w), obs["goal_h"],
                           atol=0.5)
    assert {"velocity_b", "acceleration_b", "goal_b"}.isdisjoint(obs)


def test_straight_ahead_in_heading_frame_flies_level_along_the_heading_while_tilted():
    env, obs = tilted_quadrotor()
    p0, heading = obs["position_w"].astype(float), heading_of(obs)[:, 0]
    action = straight_ahead(env, 2.0)
    _, _, terminated, _, info = env.step(action)
    points_w = info["control_points_w"]
    assert points_w.shape == env.basis.shape
    offsets = points_w - p0
    np.testing.assert_allclose(offsets[..., 2], 0.0, atol=1e-4)  # no vertical component
    along = offsets @ heading
    np.testing.assert_allclose(along, 2.0 * plan_times(env.basis), atol=1e-4)
    np.testing.assert_allclose(offsets - along[..., None] * heading, 0.0, atol=1e-4)
    # the body-frame reading of the same action would dive (the vehicle pitches forward)
    body = action.astype(float) @ obs["rotation_wb"].T.astype(float)
    assert body[-1, -1, 2] < -0.5
    assert not terminated


def test_a_world_plan_round_trips_through_the_heading_frame():
    env, obs = tilted_quadrotor()
    p0 = obs["position_w"].astype(float)
    t = plan_times(env.basis)[..., None]
    # a climbing left turn in the world frame: p(t) = p0 + v t + a t² / 2 (exact in Bézier)
    plan_w = p0 + t * np.array([1.0, 0.4, 0.3]) + 0.5 * t**2 * np.array([0.2, 0.8, -0.2])
    action = ((plan_w - p0) @ heading_of(obs)).astype(np.float32)  # R_whᵀ (p_w − p0)
    assert env.action_space.contains(action)
    _, _, _, _, info = env.step(action.reshape(-1))  # flattened is accepted too
    np.testing.assert_allclose(info["control_points_w"], plan_w, atol=1e-4)


class FixedOutput:
    """A stand-in for the student's network: returns a fixed heading-frame output."""

    last_nonfinite_pixels = 0

    def __init__(self, output: np.ndarray) -> None:
        self.output = output

    def step(self, depth_m, velocity_h, goal_h) -> np.ndarray:
        return self.output


@pytest.mark.parametrize("platform", ["quadrotor", "fixedwing"])
def test_a_students_output_is_flown_as_the_student_planner_flies_it(platform):
    env = PilotEnv(platform, "sparse", SMALL)
    env.reset(seed=2)
    env.step(straight_ahead(env, 1.5 if platform == "quadrotor" else 10.0))
    rng = np.random.default_rng(0)
    output = rng.uniform(-2.0, 2.0, env.basis.shape) + straight_ahead(env, 1.0)
    student = StudentPlanner.__new__(StudentPlanner)  # the planner without its network
    student.network, student.config = FixedOutput(output), {"target": "control_points"}
    student.limits = False  # the env flies an action as given: no limits projection
    student.context = env.episode.context()
    expected = student.plan(env.episode.observation()).trajectory.control_points
    _, _, _, _, info = env.step(output.astype(np.float32))
    np.testing.assert_allclose(info["control_points_w"], expected, atol=1e-5)


def test_fixedwing_action_is_planar_along_its_heading():
    env = PilotEnv("fixedwing", "sparse", SMALL)
    env.reset(seed=3)
    t = plan_times(env.basis)
    turn = np.zeros(env.basis.shape, np.float32)
    turn[..., 0], turn[..., 1] = 10.0 * t, 4.0 * t**2  # 10 m/s, turning left at 8 m/s²
    for _ in range(4):
        obs, *_ = env.step(turn)
    yaw = np.arctan2(obs["rotation_wb"][1, 0], obs["rotation_wb"][0, 0])
    assert np.degrees(yaw) > 5.0  # it has turned: the plane rotation matters
    assert obs["velocity_h"][0] > 8.0 and abs(obs["velocity_h"][1]) < 1e-3
    assert obs["velocity_h"].shape == obs["goal_h"].shape == (3,)
    p0 = obs["position_w"][:2].astype(float)
    action = np.zeros(env.basis.shape, np.float32)
    action[..., 0], action[..., 1] = 10.0 * t, 3.0  # 10 m/s ahead, 3 m to the left
    _, _, _, _, info = env.step(action)
    points_w = info["control_points_w"]
    assert points_w.shape == env.basis.shape == (3, 6, 2)
    c, s = np.cos(yaw), np.sin(yaw)
    ahead, left = np.array([c, s]), np.array([-s, c])
    np.testing.assert_allclose((points_w - p0) @ ahead, 10.0 * t, atol=1e-3)
    np.testing.assert_allclose((points_w - p0) @ left, 3.0, atol=1e-3)


def test_action_to_world_is_the_students_rule():
    env, _ = tilted_quadrotor()
    observation = env.episode.observation()
    points_h = np.arange(np.prod(env.basis.shape), dtype=float).reshape(env.basis.shape)
    expected = points_h @ observation.rotation_wh.T + observation.position_w
    np.testing.assert_allclose(action_to_world(points_h, observation), expected)
    np.testing.assert_allclose(action_to_world(points_h[..., :2], observation),
                               points_h[..., :2] @ observation.rotation_wh[:2, :2].T
                               + observation.position_w[:2])


class BodyFrameAction(PilotEnv):
    """The convention before: the action read in the (tilted) body frame."""

    def step(self, action):
        obs = self._last
        r_bh = obs.rotation_wb.T @ obs.rotation_wh
        return super().step(np.asarray(action, dtype=float) @ r_bh.T)


class BodyFrameObservation(PilotEnv):
    """The convention before: the observation's vectors in the body frame."""

    def _obs(self, observation):
        obs = super()._obs(observation)
        r_bh = (observation.rotation_wb.T @ observation.rotation_wh).astype(np.float32)
        for key in ("velocity_h", "acceleration_h", "goal_h"):
            obs[key] = r_bh @ obs[key]
        return obs


@pytest.mark.parametrize(("env_class", "reason"), [
    (BodyFrameAction, "heading-frame control points"),
    (BodyFrameObservation, "not the heading-frame vector")])
def test_checker_catches_a_body_frame_convention(env_class, reason):
    with pytest.raises(AssertionError, match=reason):
        check_env(env_class("quadrotor", "sparse", SMALL))


def test_checker_catches_a_privileged_observation():
    env = PilotEnv("quadrotor", "sparse", SMALL)
    env.observation_space.spaces["arena_sdf"] = env.observation_space.spaces["goal_h"]
    with pytest.raises(AssertionError, match="observation keys"):
        check_env(env)


def test_step_before_reset_and_bad_actions_are_refused():
    env = PilotEnv("fixedwing", "sparse", SMALL)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.action_space.shape, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(env.action_space.shape, np.nan, np.float32))


# --- the action boundary: non-finite refused, out of range clipped (env.py's docstring) ---
def fresh(platform="quadrotor"):
    env = PilotEnv(platform, "sparse", SMALL)
    env.reset(seed=1)
    return env


def test_gym_make_wrappers_reach_the_env_for_every_check():
    from pilot.sim.checks import check_action, check_frames

    env = gym.make("pilot.sim.env:pilot/Quadrotor-v0", config=SMALL)
    obs, _ = env.reset(seed=2)
    check_frames(env, obs)
    ahead = straight_ahead(env, 1.0)
    assert ahead.shape == env.unwrapped.basis.shape
    nxt, _, _, _, info = env.step(ahead)
    check_action(env, obs, ahead, info)
    check_frames(env, nxt)


def test_check_env_names_an_env_that_is_not_a_pilot_env():
    env = gym.make("CartPole-v1")
    with pytest.raises(AssertionError, match="CartPoleEnv is not a pilot environment"):
        check_env(env)


@pytest.mark.parametrize("platform", ["quadrotor", "fixedwing"])
@pytest.mark.parametrize("value", [1e30, -1e30, 1e6, np.finfo(np.float32).max])
def test_a_finite_action_outside_the_space_is_clipped(platform, value):
    env = fresh(platform)
    space = env.action_space
    obs_before = env._last
    _, reward, _, _, info = env.step(np.full(space.shape, value, np.float32))
    assert info["action_clipped"] is True and np.isfinite(reward)
    limit = np.full(space.shape, space.high if value > 0 else space.low, float)
    np.testing.assert_allclose(info["control_points_w"], action_to_world(limit, obs_before))


def test_an_action_inside_the_space_is_not_clipped():
    env = fresh()
    _, _, _, _, info = env.step(straight_ahead(env, 1.0))
    assert info["action_clipped"] is False
    edge = np.full(env.action_space.shape, env.action_space.high, np.float32)
    _, _, _, _, info = fresh().step(edge)  # the boundary itself is inside
    assert info["action_clipped"] is False


@pytest.mark.parametrize(("bad", "match"), [
    (lambda shape: np.full(shape, np.nan), "finite"),
    (lambda shape: np.full(shape, np.inf), "finite"),
    (lambda shape: np.where(np.arange(np.prod(shape)).reshape(shape) == 7, -np.inf, 0.0),
     "finite"),
    (lambda shape: np.float64(1e300) * np.ones(shape, np.float32) * 1e300, "finite"),
    (lambda shape: np.zeros((2, *shape)), r"must have shape \[3, 6, 3\]"),
    (lambda shape: np.zeros(5), r"must have shape \[3, 6, 3\] \(or 54 numbers\), got \[5\]"),
    (lambda shape: [["a"] * 3] * 18, "must be 54 numbers"),
    (lambda shape: None, "must"),
    (lambda shape: {"x": 1}, "must be 54 numbers"),
])
def test_a_bad_action_is_one_line_and_leaves_the_episode_as_it_was(bad, match):
    from pilot.errors import ConfigError

    env = fresh()
    t_before = env.episode.vehicle.state.position_w.copy()
    with np.errstate(over="ignore"):
        action = bad(env.action_space.shape)
    with pytest.raises(ConfigError, match=match) as info:
        env.step(action)
    assert "\n" not in str(info.value)
    np.testing.assert_array_equal(env.episode.vehicle.state.position_w, t_before)
    _, _, _, _, ok = env.step(straight_ahead(env, 1.0))  # the episode goes on
    assert ok["outcome"] is None


def test_a_flattened_action_is_accepted():
    env = fresh()
    flat = straight_ahead(env, 1.0).ravel()
    _, _, _, _, info = env.step(flat.tolist())
    assert info["action_clipped"] is False and info["control_points_w"].shape == (3, 6, 3)


def test_the_env_flies_its_conditions_and_replays_them():
    from pilot.sim.conditions import Conditions

    windy = Conditions(wind_mps=5.0, wind_heading_deg=90.0, turbulence=True)

    def fly(conditions):
        env = PilotEnv("quadrotor", "sparse", SMALL, conditions=conditions)
        env.reset(seed=4)
        for _ in range(10):
            obs, *_ = env.step(straight_ahead(env, 1.0))
        return obs["position_w"]

    calm, blown, again = fly(None), fly(windy), fly(windy)
    assert np.array_equal(blown, again)
    assert blown[1] > calm[1] + 0.05  # pushed toward +y, where the wind blows
