"""The MPC expert's parameters (paper Table III and docs/design.md §9), per platform."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.plan import DEFAULT_PLAN, PLAN_DOMAINS
from pilot.validation import check_choice

OBSTACLE_POINT_MODES = ("nearest", "all")
GUIDES = ("astar", "curvature", "none")
LINEARIZE = ("guide", "previous")
KNOWLEDGE = ("privileged", "seen")
WEIGHT_NOTE = ("a cost weight: positive (of the wrong sign it rewards what it penalises), "
               "and past 1e6 the QP is too ill-conditioned for OSQP to meet its tolerance")
MARGIN_NOTE = ("kept inside the arena's bounds: 10 m leaves the fixed-wing's 120 × 80 m region "
               "most of its width (the quadrotor's 2.5 m-tall band allows ~1 m)")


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
            cell, the clearance a cell needs to be free (where no path keeps it, ¾ and ½ of
            it are tried, down to the vehicle radius + 5 cm), and the clearance below which
            the path pays extra (edge cost × (1 + 2 (1 − sdf / preferred))).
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
        clearance_check_m: the final clearance check (quadrotor, ``nearest``): a solved plan
            whose clearance, sampled every ``horizon / CHECK_SAMPLES`` against the scene it
            plans in (the arena, or with ``seen`` the seen surface), falls below the vehicle
            radius + this is solved again with half of each sample's slots linearised at its
            own samples instead of the guide's, up to ``CHECK_ROUNDS`` times; the plan that
            keeps the most clearance flies. The half-spaces of the guide alone let a plan that
            turns through a doorway cut the jamb between two samples (room family: 12 of 100
            grazing collisions at ``--seed 5000`` without it). None (the default): no check.
            At 0.05 m it lifts the room and the grammar at the validation seeds but loses
            one colonnade trial, so by the rule declared before (lab/expert-clearance) it is
            opt-in.
        max_iter, eps: OSQP's iteration cap and absolute/relative tolerances; max_iter None:
            4000 with ``nearest``, 20 000 with ``all`` (its thousands of rows, many nearly
            parallel at a wall, need more ADMM iterations: at 4000 the Narrow Gap runs
            fell back to braking 100 times over 100 trials and 5 of those ended in a wall).
    """

    weight_goal: float = bounded(8.0, gt=0, le=1e6, kind="computational",
                                 note=WEIGHT_NOTE)
    weight_input: float = bounded(0.4, gt=0, le=1e6, kind="computational",
                                  note=WEIGHT_NOTE)
    weight_slack_linear: float = bounded(70.0, gt=0, le=1e6, kind="computational",
                                         note=WEIGHT_NOTE)
    weight_slack_quadratic: float = bounded(50.0, gt=0, le=1e6, kind="computational",
                                            note=WEIGHT_NOTE)
    safety_distance_m: float = bounded(0.75, gt=0, le=20.0, unit="m", kind="physical",
                                       note="a clearance past 20 m, a quarter of the widest "
                                            "arena, leaves no room to fly")
    perception_range_m: float = bounded(8.0, gt=0, le=200.0, unit="m", kind="computational",
                                        note="the points in range are the QP's rows; 200 m "
                                             "already holds the fixed-wing's whole arena")
    point_spacing_m: float | None = bounded(
        None, ge=0.05, le=5.0, unit="m", kind="computational",
        note="the cloud grows as 1/spacing² (at 0.2 m the `all` mode already takes ~10 s a "
             "step); coarser than 5 m it misses the fixed-wing's 1 m-radius cylinders")
    obstacle_points: str = "nearest"
    nearest_k: int = bounded(10, ge=1, le=1000, kind="computational",
                             note="H × K half-spaces are QP rows: 15 000 at K = 1000, "
                                  "seconds of OSQP a step")
    horizon_samples: int = bounded(DEFAULT_PLAN.horizon_samples,
                                   **PLAN_DOMAINS["horizon_samples"])
    polytope_directions: int = bounded(
        8, ge=4, le=64, kind="computational",
        note="N facets per sample for speed and acceleration; at least 4 to bound the "
             "plane, and at 64 the N-gon is within 0.2 % of the ball")
    vertical_fraction: float = bounded(0.35, gt=0, lt=1, kind="definition",
                                       note="the prism's half-height as a fraction of the "
                                            "bound: at 1 it has no horizontal extent")
    guide: str = "astar"
    guide_resolution_m: float = bounded(
        0.25, ge=0.1, le=5.0, unit="m", kind="computational",
        note="the quadrotor's 3-D grid (24 × 16 × 2.5 m) holds ~1 M cells at 0.1 m, 13 "
             "edges each; cells coarser than 5 m miss the fixed-wing's obstacles")
    guide_clearance_m: float = bounded(0.4, gt=0, le=20.0, unit="m", kind="physical",
                                       note="a clearance past 20 m, a quarter of the widest "
                                            "arena, leaves no free cell")
    guide_preferred_clearance_m: float = bounded(
        1.0, gt=0, le=40.0, unit="m", kind="physical",
        note="half the fixed-wing arena's 80 m width: every cell is nearer an obstacle")
    guide_margin_m: float = bounded(0.3, gt=0, le=10.0, unit="m", kind="physical",
                                    note=MARGIN_NOTE)
    guide_turn_radius_m: float = bounded(7.5, gt=0, le=40.0, unit="m", kind="physical",
                                         note="half the fixed-wing arena's 80 m width: a "
                                              "wider turn does not fit")
    guide_search_clearance_m: float = bounded(1.5, gt=0, le=20.0, unit="m", kind="physical",
                                              note="a clearance past 20 m, a quarter of "
                                                   "the widest arena, leaves no room to fly")
    guide_clearance_weight: float = bounded(2.0, gt=0, le=1000.0, kind="computational",
                                            note="past 1000 the distance heuristic is "
                                                 "negligible beside the cost and the search "
                                                 "expands nearly every state")
    guide_speed_m_s: float | None = bounded(None, gt=0, le=40.0, unit="m/s",
                                            kind="physical",
                                            note="no vehicle here flies faster")
    guide_greed: float = bounded(1.5, ge=1, le=10.0, kind="computational",
                                 note="A*'s heuristic weight: 1 is optimal, and past 10 the "
                                      "search is already greedy best-first")
    lookahead_m: float = bounded(5.5, gt=0, le=200.0, unit="m", kind="physical",
                                 note="past the fixed-wing arena's 120 m length it is "
                                      "always the goal")
    linearize: str = "guide"
    length_scale_m: float = bounded(1.0, ge=0.01, le=100.0, unit="m", kind="computational",
                                    note="the weights are divided by L and L²: outside "
                                         "[0.01, 100] m they span 1e8 and OSQP loses the "
                                         "small terms")
    bounds_margin_m: float = bounded(0.2, gt=0, le=10.0, unit="m", kind="physical",
                                     note=MARGIN_NOTE)
    knowledge: str = "privileged"
    clearance_check_m: float | None = bounded(
        None, ge=0.0, le=5.0, unit="m", kind="physical",
        note="a check past 5 m asks for more room than the arenas' doorways give")
    max_iter: int | None = bounded(None, ge=1, le=1_000_000, kind="computational",
                                   note="OSQP's iterations: a million of the `all` mode's "
                                        "QP take minutes a step")
    eps: float = bounded(1e-3, ge=1e-10, le=1.0, kind="computational",
                         note="OSQP's tolerances: below 1e-10 double-precision ADMM never "
                              "meets them, above 1 they accept nearly any iterate")

    def __post_init__(self) -> None:
        check_choice(self.obstacle_points, OBSTACLE_POINT_MODES, "obstacle_points")
        check_choice(self.linearize, LINEARIZE, "linearize")
        check_choice(self.guide, GUIDES, "guide")
        check_choice(self.knowledge, KNOWLEDGE, "knowledge")
        if self.linearize == "guide" and self.guide == "none":
            raise ConfigError("linearize='guide' needs a guide; use linearize='previous'")
        check_domains(self)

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
