"""The ``ego`` planner in the harness: Sparse smoke flights, replay, no privileged input,
its events in the log, and its errors."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from pilot.errors import ConfigError
from pilot.planners import make
from pilot.sim.episode import run_episode
from pilot.world import Arena
from pilot.world.arenas import make_arena


@pytest.fixture(scope="module")
def sparse_logs():
    return [run_episode(make("ego"), make_arena("quadrotor", "sparse", seed), seed)
            for seed in (1000, 1001, 1002)]


@pytest.mark.slow
def test_it_flies_sparse(sparse_logs):
    assert [log.outcome for log in sparse_logs] == ["success"] * 3
    for log in sparse_logs:
        assert log.events["replan_attempt"] >= 5 and log.events["replan_progress"] >= 5
        assert log.summary()["events"] == dict(sorted(log.events.items()))
        assert log.min_clearance_m > 0.15


def test_a_seed_replays_exactly(sparse_logs):
    again = run_episode(make("ego"), make_arena("quadrotor", "sparse", 1001), 1001)
    first = sparse_logs[1]
    np.testing.assert_array_equal(again.position, first.position)
    assert again.events == first.events


def test_the_blas_thread_count_does_not_change_a_trial(sparse_logs):
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=2, user_api="blas"):  # 1007 diverged by 0.4 m before
        two = run_episode(make("ego"), make_arena("quadrotor", "sparse", 1007), 1007)
    with threadpool_limits(limits=1, user_api="blas"):
        one = run_episode(make("ego"), make_arena("quadrotor", "sparse", 1007), 1007)
    np.testing.assert_array_equal(two.position, one.position)


def test_no_arena_reaches_the_planner():
    planner = make("ego")
    assert planner.needs_privileged is False
    run_episode(planner, make_arena("quadrotor", "dense", 1003), 1003)
    seen, stack = set(), [planner]
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, (type, np.ndarray)):
            continue
        seen.add(id(obj))
        assert not isinstance(obj, Arena), "the ego planner holds an arena"
        stack.extend(gc.get_referents(obj))


def test_options_and_errors():
    planner = make("ego", replans_per_call="3", strict_limits="true")
    assert planner.config.replans_per_call == 3 and planner.config.strict_limits is True
    with pytest.raises(ConfigError, match="dist0_m"):
        make("ego", dist0_m="-1")
    # a speed no quadrotor here flies, or a pool or replan budget that would hang a trial
    for option, value in (("max_vel", "1000.0"), ("astar_pool", "1000"),
                          ("replans_per_call", "1000000"), ("lambda_collision", "-1.0")):
        with pytest.raises(ConfigError, match=rf"{option}={value} is outside its domain"):
            make("ego", **{option: value})
    with pytest.raises(ConfigError, match="quadrotor only"):
        run_episode(make("ego"), make_arena("fixedwing", "sparse", 1000), 1000)
