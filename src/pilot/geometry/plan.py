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

import math
from dataclasses import dataclass, fields

import numpy as np

from pilot.geometry.bezier import BezierBasis


@dataclass(frozen=True)
class PlanSpec:
    """M, m, T_s and H.

    Attributes:
        segments: M, Bézier segments of the plan.
        degree: m, the degree of each (≥ 2: C² junctions).
        segment_duration_s: T_s, seconds per segment.
        horizon_samples: H, constraint sample times over the horizon.

    Raises ValueError naming the field for a value of the wrong type or out of range.
    """

    segments: int = 3
    degree: int = 5
    segment_duration_s: float = 0.5
    horizon_samples: int = 15

    def __post_init__(self) -> None:
        for name, low in (("segments", 1), ("degree", 2), ("horizon_samples", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} must be an integer ≥ {low}, got {value!r}")
        value = self.segment_duration_s
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ValueError(f"segment_duration_s must be a finite number > 0 (s), got "
                             f"{value!r}")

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
