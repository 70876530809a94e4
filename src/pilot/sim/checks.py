"""An environment checker in the spirit of Stable-Baselines3's ``check_env``.

Each check takes a :class:`~pilot.sim.env.PilotEnv` or what ``gymnasium.make`` returns (the
env inside its wrappers): it steps through the wrappers and reads the env's own attributes
(``physics_hz``, ``basis``, ``episode``) from ``env.unwrapped``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from pilot.sim.env import OBSERVATION_KEYS, PilotEnv

#: names that would mean privileged state has leaked into the student's observation
PRIVILEGED_WORDS = ("arena", "obstacle", "sdf", "clearance", "surface", "map", "privileged")
#: tolerance of the frame checks (m, m/s, m/s²): the observation is float32
FRAME_ATOL = 1e-3


def heading_rotation(rotation_wb: np.ndarray) -> np.ndarray:
    """R_wh float[3, 3] of an attitude: the yaw rotation of its body x axis (z up)."""
    r = np.asarray(rotation_wb, dtype=float)
    yaw = np.arctan2(r[1, 0], r[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _base(env: PilotEnv | gym.Env) -> PilotEnv:
    """The PilotEnv itself, inside any wrappers (AssertionError if there is none)."""
    base = getattr(env, "unwrapped", env)
    assert hasattr(base, "basis") and hasattr(base, "physics_hz"), (
        f"{type(base).__name__} is not a pilot environment (no basis / physics_hz)")
    return base


def straight_ahead(env: PilotEnv | gym.Env, speed: float) -> np.ndarray:
    """The action float32[M, m+1, n] that flies along the heading at ``speed`` (m/s), level:
    control points at x_h = speed · t, every other coordinate 0."""
    basis = _base(env).basis
    times = (np.arange(basis.num_segments)[:, None]
             + np.arange(basis.points_per_segment)[None] / basis.degree) * basis.segment_duration
    action = np.zeros(basis.shape, np.float32)
    action[..., 0] = speed * times
    return action


def check_frames(env: PilotEnv | gym.Env, obs: dict[str, np.ndarray]) -> None:
    """The observation's vectors are the vehicle's state in the heading frame (gravity-aligned,
    x along the heading of ``obs["rotation_wb"]``): R_wh v_h is the world vector."""
    episode = _base(env).episode
    state = episode.vehicle.state
    r_wh = heading_rotation(obs["rotation_wb"])
    world = {"goal_h": episode.arena.goal - state.position_w,
             "velocity_h": state.velocity_w, "acceleration_h": state.acceleration_w}
    for key, expected in world.items():
        got = r_wh @ np.asarray(obs[key], dtype=float)
        assert np.allclose(got, expected, atol=FRAME_ATOL), (
            f"observation {key} is not the heading-frame vector: R_wh·{key} = {got}, "
            f"world {expected}")
    assert np.allclose(obs["position_w"], state.position_w, atol=FRAME_ATOL), (
        "observation position_w is not the vehicle's position")


def check_action(env: PilotEnv | gym.Env, obs: dict[str, np.ndarray], action: np.ndarray,
                 info: dict) -> None:
    """The action was flown as the student planner flies its output: control points relative
    to the vehicle in the heading frame of ``obs`` (the observation it was chosen on)."""
    assert "control_points_w" in info, "step() info lacks control_points_w (the flown plan)"
    basis = _base(env).basis
    n = basis.dim
    r_wh = heading_rotation(obs["rotation_wb"])[:n, :n]
    expected = (np.asarray(action, dtype=float).reshape(basis.shape) @ r_wh.T
                + np.asarray(obs["position_w"], dtype=float)[:n])
    got = np.asarray(info["control_points_w"])
    assert got.shape == expected.shape and np.allclose(got, expected, atol=FRAME_ATOL), (
        "the action is not flown as heading-frame control points relative to the vehicle "
        f"(points_w = action @ R_whᵀ + p): max error {np.abs(got - expected).max():.3g} m")


def check_env(env: PilotEnv | gym.Env, seed: int = 0, steps: int = 3) -> None:
    """Raise AssertionError (with the reason) if ``env`` breaks the contract:

    spaces hold what reset and step return; ``reset(seed)`` replays exactly (observations,
    rewards); the physics rate is a multiple of the planning rate; the observation holds
    only sensor fields; its vectors are in the heading frame and an action is flown as
    heading-frame control points relative to the vehicle (the student's convention),
    checked while flying straight ahead — the quadrotor tilts as it speeds up, so a body
    frame in either place fails. ``env`` may be wrapped (``gymnasium.make``): it is stepped
    through its wrappers, its own attributes read from ``env.unwrapped``.
    """
    base = _base(env)
    assert base.physics_hz % base.planning_hz == 0, (
        f"physics rate {base.physics_hz} Hz is not divisible by planning {base.planning_hz} Hz")
    keys = set(env.observation_space.spaces)
    assert keys == set(OBSERVATION_KEYS), f"observation keys {sorted(keys)}"
    leaked = [k for k in keys if any(word in k.lower() for word in PRIVILEGED_WORDS)]
    assert not leaked, f"privileged field(s) in the observation: {leaked}"
    assert env.action_space.shape == base.basis.shape, (
        f"action space {env.action_space.shape}, the plan's control points {base.basis.shape}")

    def rollout():
        obs, _ = env.reset(seed=seed)
        assert env.observation_space.contains(obs), "reset() observation outside its space"
        check_frames(env, obs)
        context = base.episode.context()
        ahead = straight_ahead(env, max(0.5 * context.max_speed, context.min_speed))
        assert env.action_space.contains(ahead), "a straight-ahead action outside the space"
        trace = [obs]
        for _ in range(steps):
            before = obs
            obs, reward, terminated, truncated, info = env.step(ahead)
            assert env.observation_space.contains(obs), "step() observation outside its space"
            assert isinstance(reward, float) and np.isfinite(reward), f"reward {reward!r}"
            check_frames(env, obs)
            check_action(env, before, ahead, info)
            trace.append((obs, reward))
            if terminated or truncated:
                break
        return trace

    first, second = rollout(), rollout()
    assert len(first) == len(second), "reset(seed) does not replay: episode lengths differ"
    for a, b in zip(first, second, strict=True):
        obs_a, obs_b = (a[0], b[0]) if isinstance(a, tuple) else (a, b)
        for key in OBSERVATION_KEYS:
            assert np.array_equal(obs_a[key], obs_b[key]), f"reset(seed) does not replay {key}"
        if isinstance(a, tuple):
            assert a[1] == b[1], "reset(seed) does not replay the rewards"
    assert env.action_space.contains(np.zeros(env.action_space.shape, np.float32))
