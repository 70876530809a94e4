import numpy as np
import pytest

from pilot.expert import ExpertConstraints
from pilot.planners import make
from pilot.sim import Episode, EpisodeConfig, run_episode
from pilot.world import Arena, Cylinder, make_arena
from pilot.world.arenas import LAYOUTS

SMALL = EpisodeConfig(depth_height=16, depth_width=28)
DENSE_T = np.linspace(0.0, 1.5, 301)


def fly(planner, arena, seed, steps):
    """Plans (with the state each was made from) of the first ``steps`` planning steps."""
    episode = Episode(arena, seed, config=SMALL)
    observation = episode.reset()
    planner.reset(episode.context())
    out = []
    while observation is not None and len(out) < steps:
        plan = planner.plan(observation, arena)
        out.append((observation, plan))
        observation = episode.advance(plan)
    return out


@pytest.mark.parametrize(("mode", "arena_name", "steps"),
                         [("nearest", "dense", 25), ("all", "sparse", 5)])  # `all` is slow
def test_real_plans_respect_the_bounds_and_are_c2(mode, arena_name, steps):
    arena = make_arena("quadrotor", arena_name, 3)
    plans = fly(make("expert", obstacle_points=mode), arena, 3, steps)
    assert len(plans) == steps
    for observation, plan in plans:
        assert not plan.info.get("fallback")
        curve = plan.trajectory
        speed = np.linalg.norm(curve.velocity(DENSE_T), axis=1)
        accel = np.linalg.norm(curve.acceleration(DENSE_T), axis=1)
        assert speed.max() <= 3.0 * 1.005 and accel.max() <= 4.0 * 1.005
        np.testing.assert_allclose(curve.position(0.0), observation.position_w, atol=1e-3)
        for junction in (0.5, 1.0):
            for order in range(3):
                left = curve.derivative(junction - 1e-7, order)
                right = curve.derivative(junction, order)
                np.testing.assert_allclose(left, right, atol=1e-2)


def test_plans_expose_the_constraints_for_the_student():
    arena = make_arena("quadrotor", "moderate", 0)
    ((_, plan),) = fly(make("expert"), arena, 0, 1)
    c = plan.info["constraints"]
    assert isinstance(c, ExpertConstraints)
    assert c.normals.shape == (15, 10, 3) and c.offsets.shape == (15, 10)
    used = np.isfinite(c.offsets)
    np.testing.assert_allclose(np.linalg.norm(c.normals[used], axis=-1), 1.0)
    assert c.velocity_normals.shape[1] == 3 and c.velocity_bound.shape == (10,)
    assert c.min_speed == 0.0 and c.headings is None


def test_fixed_wing_plans_keep_the_speed_band():
    arena = make_arena("fixedwing", "sparse", 1)
    for _, plan in fly(make("expert"), arena, 1, 15):
        c = plan.info["constraints"]
        assert c.min_speed == 8.0 and c.headings.shape[1] == 2
        speed = np.linalg.norm(plan.trajectory.velocity(DENSE_T[100:]), axis=1)
        assert speed.min() >= 8.0 - 0.05 and speed.max() <= 12.0 * 1.005


@pytest.mark.parametrize("mode", ["nearest", "all"])
def test_expert_avoids_the_cylinder_that_straight_hits(mode):
    lay = LAYOUTS["quadrotor"]
    pole = Cylinder((10.0, 0.0, 2.0), (0, 0, 1), 0.3, 4.0)
    arena = Arena("quadrotor", "hand", 0, [0, 0, 1.5], [20, 0, 1.5], lay.bounds, [pole])
    assert run_episode(make("straight"), arena, 0, config=SMALL).outcome == "collision"
    log = run_episode(make("expert", obstacle_points=mode), arena, 0, config=SMALL)
    assert log.outcome == "success" and log.fallbacks == 0
    assert log.min_clearance_m > 0.5


def test_solver_failure_is_a_counted_braking_fallback():
    arena = make_arena("quadrotor", "sparse", 0)
    plans = fly(make("expert", max_iter=1), arena, 0, 12)
    assert all(plan.info["fallback"] for _, plan in plans)
    for _, plan in plans:
        speed = np.linalg.norm(plan.trajectory.velocity(DENSE_T), axis=1)
        assert speed[-1] < 1e-6 and np.all(np.diff(speed) <= 1e-9)  # brakes to rest
        assert np.linalg.norm(plan.trajectory.acceleration(DENSE_T), axis=1).max() <= 4.0
    log = run_episode(make("expert", max_iter=1), arena, 0, config=SMALL)
    assert log.fallbacks == len(log.plan_index) > 0


def test_bad_options_and_missing_arena_are_refused():
    with pytest.raises(ValueError, match="choose one of: nearest, all"):
        make("expert", obstacle_points="some")
    with pytest.raises(ValueError, match="no option"):
        make("expert", colour=1)
    with pytest.raises(ValueError, match="nearest_k=0 is outside its domain 1 ≤ x"):
        make("expert", nearest_k=0)
    expert = make("expert")
    episode = Episode(make_arena("quadrotor", "sparse", 0), 0, config=SMALL)
    observation = episode.reset()
    expert.reset(episode.context())
    with pytest.raises(ValueError, match="needs the arena"):
        expert.plan(observation, None)


def test_fixed_wing_expert_flies_its_curvature_guide_through_the_dense_arena():
    arena = make_arena("fixedwing", "dense", 2)
    planner = make("expert")
    log = run_episode(planner, arena, 2, config=SMALL)
    assert log.outcome == "success" and log.fallbacks == 0
    assert len(planner.guide.points) > 50  # the hybrid-A* guide, not the grid's corners


TIGHT = {"obstacle_points": "all", "eps": 1e-7, "max_iter": 50000}


def _approaching_a_pole():
    """(arena, episode, observation) 3.5 m before a pole, flying straight at it."""
    lay = LAYOUTS["quadrotor"]
    pole = Cylinder((10.0, 0.0, 2.0), (0, 0, 1), 0.3, 4.0)
    arena = Arena("quadrotor", "hand", 0, [0, 0, 1.5], [20, 0, 1.5], lay.bounds, [pole])
    episode = Episode(arena, 0, config=SMALL)
    observation = episode.reset()
    straight = make("straight")
    straight.reset(episode.context())
    while observation.position_w[0] < 6.5:
        observation = episode.advance(straight.plan(observation))
    return arena, episode, observation


def test_all_mode_drops_only_halfspaces_that_cannot_bind():
    """Solved tightly from one state, the `all` QP less the points that cannot bind gives
    the plan of the QP with every point in range."""
    arena, episode, observation = _approaching_a_pole()
    lay, tight = LAYOUTS["quadrotor"], TIGHT
    pruned, full = make("expert", **tight), make("expert", **tight)
    full._can_bind = lambda p0, v0, p_bar, points: np.ones((len(p_bar), len(points)), bool)
    plans = []
    for planner in (pruned, full):
        planner.reset(episode.context())
        plans.append(planner.plan(observation, arena))
    t = np.linspace(0.0, 1.5, 31)
    np.testing.assert_allclose(plans[0].trajectory.position(t), plans[1].trajectory.position(t),
                               atol=1e-3)
    kept = np.isfinite(plans[0].info["constraints"].offsets).sum()
    assert kept < 0.5 * np.isfinite(plans[1].info["constraints"].offsets).sum()
    free = make("expert", **tight)  # the pole matters here: without it the plan differs
    free.reset(episode.context())
    empty = Arena("quadrotor", "hand", 0, [0, 0, 1.5], [20, 0, 1.5], lay.bounds, [])
    assert np.abs(free.plan(observation, empty).trajectory.position(t)
                  - plans[0].trajectory.position(t)).max() > 0.1


def test_unused_slots_do_not_change_the_all_mode_plan(monkeypatch):
    """The `all` QP is sized to the points that can bind (slot_capacity); solved tightly,
    the same step with 30 % + 8 padding slots per sample plans the same trajectory."""
    from pilot.expert import mpc

    assert list(mpc.slot_capacity(np.array([0, 3, 5]))) == [1, 3, 5]
    arena, episode, observation = _approaching_a_pole()
    plans, rows = [], []
    for capacity in (mpc.slot_capacity, lambda c: np.ceil(1.3 * c).astype(int) + 8):
        monkeypatch.setattr(mpc, "slot_capacity", capacity)
        planner = make("expert", **TIGHT)
        planner.reset(episode.context())
        plans.append(planner.plan(observation, arena))
        rows.append(planner._qp.ns)
    assert rows[0] < rows[1]
    t = np.linspace(0.0, 1.5, 31)
    np.testing.assert_allclose(plans[0].trajectory.position(t), plans[1].trajectory.position(t),
                               atol=1e-3)


def test_the_final_clearance_check_keeps_the_plan_off_a_doorway_jamb():
    """A validation scene of the held-out room family (seed 5009, not a reporting seed) in
    which the guide's half-spaces alone let the plan cut a doorway's jamb between two
    samples: with the check the trial succeeds, and every plan it re-solved keeps more
    clearance than the one it replaced (privileged SDF, dense over the horizon)."""
    from pilot.expert import mpc

    arena = make_arena("quadrotor", "room", 5009)
    unchecked = run_episode(make("expert"), arena, 5009)
    assert unchecked.outcome == "collision"
    seen = []
    original = mpc.MPCExpert._check_clearance

    def spy(self, points, y, p0, *args):
        chosen = original(self, points, y, p0, *args)
        times = np.linspace(0.0, self.context.basis.horizon, 241)
        sampling = self.context.basis.scalar_sampling_matrix(times, 0)
        seen.append([arena.sdf(sampling @ q.reshape(-1, 3) + p0).min()
                     for q in (points, chosen[0])])
        return chosen

    mpc.MPCExpert._check_clearance = spy
    try:
        checked = run_episode(make("expert", clearance_check_m=0.05), arena, 5009)
    finally:
        mpc.MPCExpert._check_clearance = original
    assert checked.outcome == "success"
    before, after = np.array(seen).T
    assert np.all(after >= before - 1e-3)  # (241 samples here, 61 in the check)
    assert np.any(after > before + 0.02)
