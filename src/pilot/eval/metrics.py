"""The paper's metrics (§IV-B), computed from episode logs.

With N_t trials and N_s successes (D2NO, TL, CT, THS and TCS use the successes only):

- SR = N_s / N_t × 100 (%).
- D2NO = mean over successes of min over the trajectory of the exact distance from the
  vehicle centre to the nearest obstacle surface (m), from the logged exact SDF.
- TL = mean over successes of Σ ‖p(t+1) − p(t)‖ over the physics-rate samples (m).
- CT = mean over successes of the mean compute time per planning step (ms). The paper's
  formula sums the steps of a trial, but its text ("the mean processing time per planning
  step") and its magnitudes (≈ 54 ms for the MPC) are per step: we follow the text.
- THS, as the paper writes it: with r_t = v_y / v_x at each planning step,
  μ = mean_k (Σ_t r_t / (T_k − 1)), σ² = mean_k (Σ_t (r_t − μ)² / (T_k − 1)). The ratio is
  signed, as printed; samples with v_x below ``min_forward_speed`` (the start from rest)
  are left out, since the ratio is undefined there.
- Over-limit shares (ours; the paper states that PILOT's profiles respect the limits):
  ``over_speed_pct`` and ``over_accel_pct``, the mean over **all** trials (a crash's flight
  too) of the share of flight time (physics-rate samples) at which the flown ‖v‖ or ‖a‖
  exceeds the vehicle's ``max_speed`` or ``max_acceleration`` (%). For a vehicle with a
  stall bound (the fixed-wing), ``under_speed_pct`` (the flown speed below it: zero while
  the aircraft model holds its speed band) and ``under_speed_cmd_pct`` (the plan asking for
  a speed below it, which the aircraft clips), likewise; None for the quadrotor.
- TCS: with u_i the commanded acceleration at planning step i (the plan's acceleration),
  μ = mean_k (Σ_i ‖u_{i+1} − u_i‖ / (T_k − 1)), σ² likewise with (‖Δu‖ − μ)².

An undefined value (no success) is ``None``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from pilot.data.schema import OUTCOMES
from pilot.errors import ConfigError
from pilot.sim.log import EpisodeLog

MIN_FORWARD_SPEED = 0.1  # m/s


def _successes(logs: Sequence[EpisodeLog]) -> list[EpisodeLog]:
    return [log for log in logs if log.success]


def success_rate(logs: Sequence[EpisodeLog]) -> float:
    if not logs:
        raise ConfigError("no trials to score")
    return 100.0 * len(_successes(logs)) / len(logs)


def _mean_over_successes(logs: Sequence[EpisodeLog], value) -> float | None:
    wins = _successes(logs)
    return float(np.mean([value(log) for log in wins])) if wins else None


def d2no(logs: Sequence[EpisodeLog]) -> float | None:
    return _mean_over_successes(logs, lambda log: log.min_clearance_m)


def trajectory_length(logs: Sequence[EpisodeLog]) -> float | None:
    return _mean_over_successes(logs, lambda log: log.path_length_m)


def computation_time_ms(logs: Sequence[EpisodeLog]) -> float | None:
    return _mean_over_successes(logs, lambda log: 1e3 * log.mean_compute_s)


def _paper_mean_var(series: list[np.ndarray], ddof: int) -> tuple[float | None, float | None]:
    """μ = mean_k Σ x / (len(x) − ddof) and σ² = mean_k Σ (x − μ)² / (len(x) − ddof).

    THS sums T_k ratios over T_k − 1 (``ddof=1``); TCS sums the T_k − 1 changes over
    T_k − 1 (``ddof=0``). Trials with no usable term are skipped.
    """
    series = [x for x in series if len(x) - ddof >= 1]
    if not series:
        return None, None
    mean = float(np.mean([x.sum() / (len(x) - ddof) for x in series]))
    var = float(np.mean([((x - mean) ** 2).sum() / (len(x) - ddof) for x in series]))
    return mean, var


def heading_ratios(log: EpisodeLog, min_forward_speed: float = MIN_FORWARD_SPEED) -> np.ndarray:
    """r_t = v_y / v_x at each planning step with v_x ≥ ``min_forward_speed``."""
    v = log.velocity[log.plan_index]
    v = v[v[:, 0] >= min_forward_speed]
    return v[:, 1] / v[:, 0]


def control_changes(log: EpisodeLog) -> np.ndarray:
    """‖u_{i+1} − u_i‖ between consecutive planning steps (m/s²)."""
    u = log.acceleration_cmd[log.plan_index]
    return np.linalg.norm(np.diff(u, axis=0), axis=1)


def ths(logs: Sequence[EpisodeLog]) -> tuple[float | None, float | None]:
    return _paper_mean_var([heading_ratios(log) for log in _successes(logs)], ddof=1)


def tcs(logs: Sequence[EpisodeLog]) -> tuple[float | None, float | None]:
    return _paper_mean_var([control_changes(log) for log in _successes(logs)], ddof=0)


def over_limit_pct(logs: Sequence[EpisodeLog], share) -> float | None:
    """100 × the mean over all trials of ``share(log)`` (None where a log has no limits)."""
    values = [share(log) for log in logs]
    return None if not values or None in values else 100.0 * float(np.mean(values))


def summarize(logs: Sequence[EpisodeLog]) -> dict:
    """All metrics: ``sr`` (%), ``d2no``, ``tl`` (m), ``ct_ms``, THS and TCS mean and
    variance, the over-limit shares (%), the count of each outcome and (planners that
    report them) the total of each planner event."""
    ths_mean, ths_var = ths(logs)
    tcs_mean, tcs_var = tcs(logs)
    events: dict[str, int] = {}
    for log in logs:
        for name, count in log.events.items():
            events[name] = events.get(name, 0) + count
    return {"sr": success_rate(logs), "d2no": d2no(logs), "tl": trajectory_length(logs),
            "ct_ms": computation_time_ms(logs), "ths_mean": ths_mean, "ths_var": ths_var,
            "tcs_mean": tcs_mean, "tcs_var": tcs_var,
            "over_speed_pct": over_limit_pct(logs, lambda log: log.over_speed_share),
            "over_accel_pct": over_limit_pct(logs, lambda log: log.over_acceleration_share),
            "under_speed_pct": over_limit_pct(logs, lambda log: log.under_speed_share),
            "under_speed_cmd_pct": over_limit_pct(
                logs, lambda log: log.under_speed_command_share),
            "outcomes": {o: sum(log.outcome == o for log in logs) for o in OUTCOMES},
            **({"events": dict(sorted(events.items()))} if events else {})}


def wilson(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """The 95 % Wilson score interval of a success rate, in % (Wilson 1927), inside [0, 100].

    The bounds at the ends are exact: 0 for 0 successes and 100 for ``trials`` successes (in
    floating point ``centre ± half`` misses them by an ulp, which would read as "100 % is
    outside the interval")."""
    if trials <= 0:
        raise ValueError("an interval needs at least one trial")
    if not 0 <= successes <= trials:
        raise ValueError(f"successes must be in [0, {trials}], got {successes}")
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials**2)) / (1 + z * z / trials)
    low = 0.0 if successes == 0 else 100 * min(max(centre - half, 0.0), p)
    high = 100.0 if successes == trials else 100 * max(min(centre + half, 1.0), p)
    return low, high
