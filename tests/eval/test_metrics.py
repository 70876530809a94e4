import numpy as np
import pytest

from pilot.eval import metrics
from pilot.sim import EpisodeLog


def hand_log(outcome, positions, velocities, acc_cmd, clearance, compute_s, plan_index):
    n = len(positions)
    return EpisodeLog(
        seed=0, platform="quadrotor", arena="hand", start=np.zeros(3), goal=np.zeros(3),
        t=np.arange(n) * 0.1, position=np.array(positions, float),
        velocity=np.array(velocities, float), acceleration=np.zeros((n, 3)),
        acceleration_cmd=np.array(acc_cmd, float), yaw=np.zeros(n),
        clearance=np.array(clearance, float), plan_index=np.array(plan_index),
        plan_compute_s=np.array(compute_s, float), outcome=outcome)


@pytest.fixture
def logs():
    # success 1: a 3-4-5 step then 1 m: TL = 6; min clearance 0.4; compute 1, 3 ms
    a = hand_log("success", [[0, 0, 0], [3, 4, 0], [4, 4, 0]],
                 [[1, 0, 0], [1, 1, 0], [2, -1, 0]],
                 [[0, 0, 0], [3, 4, 0], [3, 4, 0]], [0.9, 0.4, 0.7], [1e-3, 3e-3],
                 [0, 1, 2])
    # success 2: TL = 2; min clearance 0.8; compute 2 ms; v_x = 0 sample excluded
    b = hand_log("success", [[0, 0, 0], [0, 2, 0]], [[0, 0, 0], [4, 2, 0]],
                 [[0, 0, 0], [0, 0, 1]], [1.0, 0.8], [2e-3], [0, 1])
    c = hand_log("collision", [[0, 0, 0], [9, 0, 0]], [[1, 0, 0], [1, 0, 0]],
                 [[0, 0, 0], [0, 0, 0]], [0.2, 0.1], [5e-3], [0, 1])
    return [a, b, c]


def test_sr_d2no_tl_ct_by_hand(logs):
    assert metrics.success_rate(logs) == pytest.approx(200 / 3)
    assert metrics.d2no(logs) == pytest.approx((0.4 + 0.8) / 2)
    assert metrics.trajectory_length(logs) == pytest.approx((6.0 + 2.0) / 2)
    assert metrics.computation_time_ms(logs) == pytest.approx((2.0 + 2.0) / 2)


def test_ths_as_the_paper_writes_it(logs):
    # ratios v_y / v_x: trial a: 0, 1, -0.5 (T=3); trial b: 0.5 only (T=1: skipped)
    mean, var = metrics.ths(logs)
    mu = (0 + 1 - 0.5) / (3 - 1)
    assert mean == pytest.approx(mu)
    assert var == pytest.approx(((0 - mu) ** 2 + (1 - mu) ** 2 + (-0.5 - mu) ** 2) / 2)


def test_tcs_as_the_paper_writes_it(logs):
    # ‖Δu‖: trial a: 5, 0 (T = 3 plan steps); trial b: 1 (T = 2)
    mean, var = metrics.tcs(logs)
    mu = ((5 + 0) / 2 + 1 / 1) / 2
    assert mean == pytest.approx(mu)
    assert var == pytest.approx((((5 - mu) ** 2 + (0 - mu) ** 2) / 2 + (1 - mu) ** 2) / 2)


def test_summary_counts_outcomes_and_handles_no_success(logs):
    s = metrics.summarize(logs)
    assert s["outcomes"] == {"success": 2, "collision": 1, "timeout": 0, "out_of_bounds": 0}
    none = metrics.summarize([logs[2]])
    assert none["sr"] == 0.0
    assert none["d2no"] is none["tl"] is none["ct_ms"] is none["ths_mean"] is None
    with pytest.raises(ValueError, match="no trials"):
        metrics.success_rate([])


def test_over_limit_shares_by_hand(logs):
    a, b, c = logs
    for log in logs:
        log.max_speed, log.max_acceleration = 3.0, 4.0
    a.acceleration = np.array([[0, 0, 0], [3, 3, 0], [0, 0, 4.5]], float)  # 2 of 3 above 4
    # speeds: a √2 < 3, b 0 and √20 > 3 (1 of 2), c 1 (none)
    assert a.over_acceleration_share == pytest.approx(2 / 3)
    assert b.over_speed_share == pytest.approx(1 / 2) and c.over_speed_share == 0.0
    summary = metrics.summarize(logs)  # the mean over all trials, the collision too
    assert summary["over_speed_pct"] == pytest.approx(100 * (0 + 0.5 + 0) / 3)
    assert summary["over_accel_pct"] == pytest.approx(100 * (2 / 3) / 3)
    a.max_speed = None  # a log without its limits: no share to report
    assert metrics.summarize(logs)["over_speed_pct"] is None


def test_planner_events_are_totalled_and_absent_when_none(logs):
    assert "events" not in metrics.summarize(logs)
    logs[0].events = {"replan_attempt": 3, "emergency_stop": 1}
    logs[2].events = {"replan_attempt": 2}
    assert metrics.summarize(logs)["events"] == {"emergency_stop": 1, "replan_attempt": 5}


def test_wilson_bounds_stay_inside_0_100_and_are_exact_at_the_ends():
    """Every k ≤ n ≤ 500: 0 ≤ low ≤ 100 k/n ≤ high ≤ 100, low is 0 exactly when k = 0 and
    high 100 exactly when k = n (floating point alone gives 99.99999999999999 for 10/10)."""
    for n in range(1, 501):
        for k in range(n + 1):
            low, high = metrics.wilson(k, n)
            assert 0.0 <= low <= 100 * k / n <= high <= 100.0, (k, n)
            assert (low == 0.0) == (k == 0), (k, n, low)
            assert (high == 100.0) == (k == n), (k, n, high)


def test_wilson_bounds_solve_the_score_equation():
    """Inside (0, 1) each bound p solves |k/n − p| = z √(p(1 − p)/n), an independent form."""
    z = 1.959964
    for k, n in ((1, 100), (50, 100), (98, 100), (3, 7), (9, 10)):
        for p in (x / 100 for x in metrics.wilson(k, n)):
            assert abs(k / n - p) == pytest.approx(z * (p * (1 - p) / n) ** 0.5, abs=1e-9)


@pytest.mark.parametrize(("k", "n"), [(11, 10), (-1, 10), (0, 0)])
def test_wilson_refuses_counts_outside_the_trials(k, n):
    with pytest.raises(ValueError):
        metrics.wilson(k, n)
