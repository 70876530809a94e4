"""The plan's shape, one definition for the episode, the expert and the student.

A plan is M Bézier segments of degree m, each T_s seconds long (horizon T_h = M·T_s), whose
constraints (the expert's obstacle half-spaces, the student's acceleration target) are
taken at H sample times t_i = i·T_h/H, i = 1 … H, after the planning time.

The configs that carry a plan (``pilot.sim.episode.EpisodeConfig``,
``pilot.expert.config.MPCExpertConfig``, ``pilot.policy.config.PolicyConfig``) keep their
own flat fields with these names (``segments``, ``degree``, ``segment_duration_s``,
``horizon_samples``: what their files on disk hold), take their defaults from
:data:`DEFAULT_PLAN` and build a :class:`PlanSpec` of them (``.plan``) that checks them; two
configs agree when their ``PlanSpec`` (of the fields each has) are equal.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.geometry.bezier import BezierBasis

#: the domain of each plan field (:func:`pilot.domain.bounded`'s keywords), shared by every
#: config that carries the plan's flat fields: ``bounded(default, **PLAN_DOMAINS[name])``
PLAN_DOMAINS: dict[str, dict[str, Any]] = {
    "segments": dict(ge=1, le=20, kind="computational",
                     note="M segments are M (m + 1) n QP variables and the student's output "
                          "rows; 20 is far past the paper's 3"),
    "degree": dict(ge=2, le=12, kind="computational",
                   note="≥ 2 for C² junctions; the QP's variables and the student's "
                        "outputs grow with m + 1: 12 is far past the paper's 5"),
    "segment_duration_s": dict(ge=0.01, le=10.0, unit="s", kind="computational",
                               note="the derivative maps scale as 1/T_s²: below 10 ms they "
                                    "swamp the QP; a 10 s segment reaches past every "
                                    "sensor's range"),
    "horizon_samples": dict(ge=1, le=200, kind="computational",
                            note="H sample times are H × K rows of the expert's QP and the "
                                 "acceleration target's length; 200 is ~13× the paper's 15"),
}


@dataclass(frozen=True)
class PlanSpec:
    """M, m, T_s and H.

    Attributes:
        segments: M, Bézier segments of the plan.
        degree: m, the degree of each (≥ 2: C² junctions).
        segment_duration_s: T_s, seconds per segment.
        horizon_samples: H, constraint sample times over the horizon.

    Raises ValueError naming the field for a value of the wrong type, and
    :class:`~pilot.errors.ConfigError` (a ValueError) for one outside its domain
    (:data:`PLAN_DOMAINS`).
    """

    segments: int = bounded(3, **PLAN_DOMAINS["segments"])
    degree: int = bounded(5, **PLAN_DOMAINS["degree"])
    segment_duration_s: float = bounded(0.5, **PLAN_DOMAINS["segment_duration_s"])
    horizon_samples: int = bounded(15, **PLAN_DOMAINS["horizon_samples"])

    def __post_init__(self) -> None:
        for name in ("segments", "degree", "horizon_samples"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{name} must be an integer, got {value!r}")
        value = self.segment_duration_s
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"segment_duration_s must be a number (s), got {value!r}")
        check_domains(self)

    @classmethod
    def of(cls, config) -> PlanSpec:
        """The plan of any object with some of these fields as attributes (the others:
        :data:`DEFAULT_PLAN`'s)."""
        return cls(**{f.name: getattr(config, f.name) for f in fields(cls)
                      if hasattr(config, f.name)})

    @property
    def horizon_s(self) -> float:
        """T_h = M·T_s (s)."""
        return self.segments * self.segment_duration_s

    def sample_times(self) -> np.ndarray:
        """float[H]: t_i = i·T_h/H (s after the planning time), i = 1 … H."""
        return np.arange(1, self.horizon_samples + 1) * (self.horizon_s / self.horizon_samples)

    def basis(self, dim: int) -> BezierBasis:
        """The Bézier basis of this shape in ``dim`` (n) dimensions."""
        return BezierBasis(self.degree, self.segments, float(self.segment_duration_s), dim)


#: the paper's plan (M = 3, m = 5, T_s = 0.5 s, H = 15), every config's default
DEFAULT_PLAN = PlanSpec()
