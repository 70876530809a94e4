"""The MPC expert's parameters (paper Table III and docs/design.md §9), per platform."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

from pilot.errors import ConfigError
from pilot.geometry.plan import DEFAULT_PLAN
from pilot.validation import check_choice

OBSTACLE_POINT_MODES = ("nearest", "all")
GUIDES = ("astar", "curvature", "none")
LINEARIZE = ("guide", "previous")
KNOWLEDGE = ("privileged", "seen")


@dataclass(frozen=True)
class MPCExpertConfig:
    """Weights, margins and solver settings of the privileged MPC expert.

    The speed and acceleration bounds come from the vehicle (the planner's
    ``EpisodeContext``); everything else is here. Units: metres, seconds.

    Attributes:
        weight_goal, weight_input: λ_g, λ_u of J_g and J_u (paper eqs. 13–14).
        weight_slack_linear, weight_slack_quadratic: λ_s1, λ_s2 of J_s (eq. 15).
        safety_distance_m: d_s, the clearance each sample keeps from each point (eq. 16).
        perception_range_m: privileged points farther than this from the vehicle are unseen.
        point_spacing_m: spacing of the privileged surface point cloud; None: 0.2 m with
            ``nearest`` and 0.5 m with ``all`` (quadrotor; 1 m and 2.5 m for the fixed-wing) —
            at 0.2 m, ``all`` meets ~6000 points within 8 m in the Dense arena, 90 000
            constraints, and OSQP takes ~10 s a step.
        obstacle_points: ``nearest`` (the ``nearest_k`` points nearest each sample's
            linearisation point, our fast default) or ``all`` (every point in range: the
            paper's formulation; the half-spaces that no reachable sample position can
            violate are left out of the QP, which does not change its solution — see
            ``MPCExpert._can_bind``).
        nearest_k: K of the ``nearest`` mode.
        horizon_samples: H, sample times every horizon / H s (the plan's,
            :class:`~pilot.geometry.plan.PlanSpec`; the episode sets M, m and T_s).
        polytope_directions: N, facets around the vertical of the inner polyhedral
            approximation of the norm balls (an N-gon in 2-D, an N-gon prism in 3-D).
        vertical_fraction: the 3-D prism's half-height as a fraction of the bound (so the
            quadrotor's climb rate is ≤ 0.35 × 3 m/s and its horizontal speed
            ≤ cos(π/N) √(1 − 0.35²) × 3 m/s = 2.60 m/s with N = 8).
        guide: ``astar`` (an upper-level path on the privileged map; its point
            ``lookahead_m`` ahead is the goal of J_g), ``curvature`` (2-D only, the
            fixed-wing's default: a hybrid-A* path of bounded curvature whose L1 flight keeps
            its clearance, :func:`pilot.expert.guide.curvature_bounded_path`; ``astar`` where
            none is found) or ``none`` (the goal itself).
        guide_resolution_m, guide_clearance_m, guide_preferred_clearance_m: the guide's grid
            cell, the clearance a cell needs to be free, and the clearance below which the
            path pays extra (edge cost × (1 + 2 (1 − sdf / preferred))).
        guide_margin_m: the guide keeps this much farther inside the bounds than the plan.
        guide_turn_radius_m: the ``curvature`` guide's smallest turn radius (m): 7.5 m =
            1.2 × the 6.25 m that 10 m/s needs at 16 m/s² (at ``guide_speed_m_s`` = 9 m/s it
            asks 10.8 m/s² of the 16 available, a margin for L1's transients).
        guide_search_clearance_m: the clearance (m) the ``curvature`` guide's simulated L1
            flight first asks for (fixed-wing 2.5 = d_s + the 0.5 m vehicle radius), then
            0.5 m less each try down to ``guide_clearance_m``.
        guide_clearance_weight: w of the ``curvature`` guide's clearance cost (arc length ×
            (1 + w (1 − c / guide_preferred_clearance_m)²)).
        guide_greed: the ``curvature`` guide's heuristic weight (≥ 1; 1.5: a faster search, a
            path at most 1.5 × costlier than the best).
        guide_speed_m_s: None (J_g pulls every sample toward the one local goal, the paper's
            form) or a speed (m/s): J_g's goal at sample t_i is the guide's point
            ``guide_speed_m_s × t_i`` ahead of the progress, so the plan tracks the guide in
            time (fixed-wing: 9 m/s, the speed the ``curvature`` guide's flight is simulated
            at).
        lookahead_m: distance ahead on the guide used as the local goal.
        length_scale_m: the unit of length the weights apply to: J_g and J_u are divided by
            L², the slack terms by L and L² (our choice: the paper's weights with lengths in
            units of L; 1 m for the quadrotor, 5 m for the fixed-wing, whose arena is 5 ×
            larger — in metres, its goal pull outweighs the slack penalty and it cuts through
            obstacles).
        linearize: where the obstacle constraints are linearised: ``previous`` (the previous
            solution, the paper's choice) or ``guide`` (points ahead on the guide path; the
            default, which keeps gaps open — see ``MPCExpert._linearisation_points``).
        bounds_margin_m: the plan's control points keep this far inside the bounds (a solve
            found infeasible is retried once without these rows, ``info["relaxed"]``).
        knowledge: what the expert knows of the obstacles: ``privileged`` (the whole arena,
            the paper's expert) or ``seen`` (quadrotor only: the surface points its depth
            camera has shown so far in the episode, unknown space free; its guide is searched
            again whenever a newly seen point comes within ``guide_clearance_m`` + the
            spacing of it — :mod:`pilot.expert.seen`; a labeller that answers with what the
            student could know).
        max_iter, eps: OSQP's iteration cap and absolute/relative tolerances; max_iter None:
            4000 with ``nearest``, 20 000 with ``all`` (its thousands of rows, many nearly
            parallel at a wall, need more ADMM iterations: at 4000 the Narrow Gap runs
            fell back to braking 100 times over 100 trials and 5 of those ended in a wall).
    """

    weight_goal: float = 8.0
    weight_input: float = 0.4
    weight_slack_linear: float = 70.0
    weight_slack_quadratic: float = 50.0
    safety_distance_m: float = 0.75
    perception_range_m: float = 8.0
    point_spacing_m: float | None = None
    obstacle_points: str = "nearest"
    nearest_k: int = 10
    horizon_samples: int = DEFAULT_PLAN.horizon_samples
    polytope_directions: int = 8
    vertical_fraction: float = 0.35
    guide: str = "astar"
    guide_resolution_m: float = 0.25
    guide_clearance_m: float = 0.4
    guide_preferred_clearance_m: float = 1.0
    guide_margin_m: float = 0.3
    guide_turn_radius_m: float = 7.5
    guide_search_clearance_m: float = 1.5
    guide_clearance_weight: float = 2.0
    guide_speed_m_s: float | None = None
    guide_greed: float = 1.5
    lookahead_m: float = 5.5
    linearize: str = "guide"
    length_scale_m: float = 1.0
    bounds_margin_m: float = 0.2
    knowledge: str = "privileged"
    max_iter: int | None = None
    eps: float = 1e-3

    def __post_init__(self) -> None:
        check_choice(self.obstacle_points, OBSTACLE_POINT_MODES, "obstacle_points")
        check_choice(self.linearize, LINEARIZE, "linearize")
        check_choice(self.guide, GUIDES, "guide")
        check_choice(self.knowledge, KNOWLEDGE, "knowledge")
        if self.linearize == "guide" and self.guide == "none":
            raise ConfigError("linearize='guide' needs a guide; use linearize='previous'")
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, (int, float)) and not isinstance(value, bool) and value <= 0:
                raise ConfigError(f"MPCExpertConfig.{f.name} must be > 0, got {value}")
        if self.polytope_directions < 4:
            raise ConfigError("MPCExpertConfig.polytope_directions must be ≥ 4")
        if self.guide_greed < 1:
            raise ConfigError("MPCExpertConfig.guide_greed must be ≥ 1")
        if not 0 < self.vertical_fraction < 1:
            raise ConfigError("MPCExpertConfig.vertical_fraction must be in (0, 1)")

    def spacing_m(self, platform: str) -> float:
        """The point-cloud spacing in use (m)."""
        if self.point_spacing_m is not None:
            return self.point_spacing_m
        scale = 5.0 if platform == "fixedwing" else 1.0
        return scale * (0.2 if self.obstacle_points == "nearest" else 0.5)

    def iteration_cap(self) -> int:
        """OSQP's max_iter in use."""
        if self.max_iter is not None:
            return self.max_iter
        return 4000 if self.obstacle_points == "nearest" else 20000

    @classmethod
    def for_platform(cls, platform: str, **overrides: Any) -> MPCExpertConfig:
        """The paper's preset of a platform, with ``overrides`` applied."""
        if platform == "quadrotor":
            base = cls()
        elif platform == "fixedwing":
            base = cls(weight_slack_linear=100.0, weight_slack_quadratic=70.0,
                       safety_distance_m=2.0, perception_range_m=40.0,
                       guide_resolution_m=1.0, guide_clearance_m=1.0,
                       guide_preferred_clearance_m=4.0, lookahead_m=15.0, length_scale_m=5.0,
                       guide="curvature", guide_search_clearance_m=2.5, guide_speed_m_s=9.0,
                       bounds_margin_m=2.0)
        else:
            check_choice(platform, ("quadrotor", "fixedwing"), "platform")
        check_overrides(overrides)
        return replace(base, **overrides)


def check_overrides(overrides: dict[str, Any]) -> None:
    names = {f.name for f in fields(MPCExpertConfig)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ConfigError(f"expert has no option(s) {unknown}; it takes: "
                          f"{', '.join(sorted(names))}")
