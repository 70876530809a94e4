"""Flight conditions: wind, odometry error, compute latency and sensor degradation, each a
typed, seeded option of the episode (``EpisodeConfig.world``; ``--world-option KEY=VALUE``).

Every condition off (the defaults) is today's trial, byte for byte: nothing here draws from
the episode's generators, and the disturbances' own generator is a further child of the
episode's seed (``SeedSequence(seed).spawn(3)[2]``), so switching one on replays from its
seed too (``latency_factor`` aside, which scales a measured time).

**Wind** (world frame, m/s): a mean wind of ``wind_mps`` blowing toward ``wind_heading_deg``
(None: drawn uniformly per trial), plus, with ``turbulence``, Dryden turbulence of the
low-altitude form (:mod:`pilot.sim.dryden`) with W20 = ``wind_mps`` (u along the mean wind,
v across it, w up), plus a 1-cosine gust of ``gust_mps`` over ``gust_s`` starting at a time
drawn uniformly in the first half of the trial's time limit, across the mean wind. How it
acts:

- quadrotor: linear rotor drag on the air-relative velocity, a = −D (v − w) with
  D = diag(``pilot.vehicles.quadrotor.WIND_DRAG_PER_S``). Drag on the vehicle's own motion
  through still air is taken as compensated by its tracker, which is the calm model, so
  wind adds a = D w, unknown to the tracker;
- fixed-wing: its speed and heading are air-relative and its ground track adds the wind's
  horizontal part (the vertical part is taken up by its altitude hold).

**Odometry error**: what the planners see (the observation's position, attitude, velocity,
and the goal in the body frame) is an estimate; truth decides collisions and success. The
estimate drifts by a random walk in distance flown: each metre adds N(0, σ²) per axis to
the position error, σ such that the RMS error after 10 m is ``drift_pct`` % of 10 m, and
N(0, σ_ψ²) to the yaw error, RMS ``yaw_drift_deg`` after 10 m. White noise of
``odometry_noise_m`` (position) and ``odometry_noise_mps`` (velocity) is added to each
observation. The tracker flies the plan through the drifted frame: each plan's references
are carried into the true frame by the estimate's error at the plan's start.

**Latency**: a plan takes effect ``latency_s`` after its observation (plus
``latency_factor`` × its measured compute time), while the vehicle keeps flying the
previous plan; a planner still busy at a planning tick skips it.

**Sensor degradation**: the stereo dropout rate × ``dropout_scale``, the disparity noise ×
``depth_noise_scale``, and each frame lost with probability ``frame_drop`` (the history
then repeats the last frame delivered).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.geometry.frames import rotation_z
from pilot.sim.dryden import DrydenFilter, low_altitude_scales

#: the distance over which the drift magnitudes are stated (m)
DRIFT_REFERENCE_M = 10.0


@dataclass(frozen=True)
class Conditions:
    """The world's conditions of a trial (module docstring); all off by default."""

    wind_mps: float = bounded(0.0, ge=0, le=20, unit="m/s", kind="physical",
                              note="a small UAV's operating limit is 10–15 m/s")
    wind_heading_deg: float | None = bounded(None, ge=-360, le=360, unit="deg",
                                             kind="definition",
                                             note="the direction the wind blows toward, "
                                                  "from world x toward y; none: drawn")
    turbulence: bool = False
    gust_mps: float = bounded(0.0, ge=0, le=20, unit="m/s", kind="physical",
                              note="a gust's peak, across the mean wind")
    gust_s: float = bounded(1.0, gt=0, le=30, unit="s", kind="physical",
                            note="the 1-cosine gust's duration")
    drift_pct: float = bounded(0.0, ge=0, le=20, unit="%", kind="physical",
                               note="RMS position error after 10 m flown; VIO: 0.5–3 %")
    yaw_drift_deg: float = bounded(0.0, ge=0, le=45, unit="deg", kind="physical",
                                   note="RMS yaw error after 10 m flown")
    odometry_noise_m: float = bounded(0.0, ge=0, le=1, unit="m", kind="physical",
                                      note="white noise on the observed position")
    odometry_noise_mps: float = bounded(0.0, ge=0, le=2, unit="m/s", kind="physical",
                                        note="white noise on the observed velocity")
    latency_s: float = bounded(0.0, ge=0, le=2, unit="s", kind="physical",
                               note="a fixed delay from observation to plan")
    latency_factor: float = bounded(0.0, ge=0, le=100, kind="physical",
                                    note="× the measured compute time, added to "
                                         "latency_s (a slower onboard computer)")
    dropout_scale: float = bounded(1.0, ge=0, le=50, kind="physical",
                                   note="× the stereo dropout rate (1 %); capped at 99 %")
    depth_noise_scale: float = bounded(1.0, ge=0, le=50, kind="physical",
                                       note="× the disparity noise (0.08 px)")
    frame_drop: float = bounded(0.0, ge=0, lt=1, kind="definition",
                                note="the probability that a frame is lost")

    def __post_init__(self) -> None:
        check_domains(self)

    @property
    def windy(self) -> bool:
        return self.wind_mps > 0 or self.gust_mps > 0

    @property
    def drifting(self) -> bool:
        return (self.drift_pct > 0 or self.yaw_drift_deg > 0 or self.odometry_noise_m > 0
                or self.odometry_noise_mps > 0)

    def changed(self) -> dict:
        """The options that differ from the defaults."""
        calm = Conditions()
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) != getattr(calm, f.name)}


class Disturbances:
    """One trial's draws of its :class:`Conditions`.

    Args:
        conditions: the options.
        rng: the trial's disturbance generator.
        dt_s: the physics step (s).
        time_limit_s: the trial's time limit (s; the gust starts in its first half).
        airspeed_mps: V of the Dryden filters (the vehicle's top speed plus the mean wind).
        altitude_m: the altitude of the Dryden scales (the start's height).
    """

    def __init__(self, conditions: Conditions, rng: np.random.Generator, dt_s: float,
                 time_limit_s: float, airspeed_mps: float, altitude_m: float) -> None:
        c = self.conditions = conditions
        self.rng, self.dt_s = rng, dt_s
        heading = rng.uniform(-math.pi, math.pi) if c.wind_heading_deg is None \
            else math.radians(c.wind_heading_deg)
        self.along_w = np.array([math.cos(heading), math.sin(heading), 0.0])
        self.across_w = np.array([-math.sin(heading), math.cos(heading), 0.0])
        self.mean_w = c.wind_mps * self.along_w
        self.gust_start_s = rng.uniform(0, time_limit_s / 2)
        self.turbulence = None
        if c.turbulence and c.wind_mps > 0:
            sigma, length = low_altitude_scales(c.wind_mps, altitude_m)
            self.turbulence = DrydenFilter(sigma, length, airspeed_mps + c.wind_mps, dt_s,
                                           rng)
        # odometry: the estimate's error (position m, yaw rad), per metre flown
        self.position_error_w = np.zeros(3)
        self.yaw_error = 0.0
        self._sigma_p = c.drift_pct / 100 * math.sqrt(DRIFT_REFERENCE_M / 3)
        self._sigma_yaw = math.radians(c.yaw_drift_deg) / math.sqrt(DRIFT_REFERENCE_M)
        self.dropped_frames = 0

    def wind(self, times_s: np.ndarray) -> np.ndarray:
        """float[K, 3] the wind (m/s, world) at the physics steps' times ``times_s``."""
        k = len(times_s)
        w = np.tile(self.mean_w, (k, 1))
        if self.turbulence is not None:
            uvw = self.turbulence.sample(k)
            w += uvw[:, :1] * self.along_w + uvw[:, 1:2] * self.across_w
            w[:, 2] += uvw[:, 2]
        if self.conditions.gust_mps > 0:
            phase = (np.asarray(times_s) - self.gust_start_s) / self.conditions.gust_s
            inside = (phase >= 0) & (phase <= 1)
            gust = np.where(inside, self.conditions.gust_mps / 2 * (1 - np.cos(2 * math.pi
                                                                              * phase)), 0)
            w += gust[:, None] * self.across_w
        return w

    def drift(self, distance_m: float) -> None:
        """Advance the odometry error by ``distance_m`` flown."""
        if distance_m <= 0:
            return
        root = math.sqrt(distance_m)
        if self._sigma_p:
            self.position_error_w += self._sigma_p * root * self.rng.standard_normal(3)
        if self._sigma_yaw:
            self.yaw_error += self._sigma_yaw * root * self.rng.standard_normal()

    def estimate(self, position_w: np.ndarray, rotation_wb: np.ndarray,
                 velocity_w: np.ndarray, acceleration_w: np.ndarray) -> tuple:
        """The estimated (position, rotation_wb, velocity, acceleration) of a true state:
        the drift's offset, its yaw (turning the attitude and the world-frame rates), and
        the white noise."""
        c = self.conditions
        r = rotation_z(self.yaw_error)
        p = position_w + self.position_error_w
        v = r @ velocity_w
        if c.odometry_noise_m:
            p = p + c.odometry_noise_m * self.rng.standard_normal(3)
        if c.odometry_noise_mps:
            v = v + c.odometry_noise_mps * self.rng.standard_normal(3)
        return p, r @ rotation_wb, v, r @ acceleration_w

    def to_true(self, points_w: np.ndarray, true_w: np.ndarray) -> np.ndarray:
        """Points of the estimated frame carried into the true one by the current error
        (the estimate of ``true_w`` is ``true_w`` + offset, turned by the yaw error about
        it), float[K, n] with n 2 or 3."""
        n = points_w.shape[1]
        r = rotation_z(-self.yaw_error)[:n, :n]
        estimate = (true_w + self.position_error_w)[:n]
        return true_w[:n] + (points_w - estimate) @ r.T

    def frame_lost(self) -> bool:
        """Whether this frame is lost (a draw only when ``frame_drop`` > 0)."""
        if self.conditions.frame_drop and self.rng.random() < self.conditions.frame_drop:
            self.dropped_frames += 1
            return True
        return False
