"""The constraint-aware imitation loss (paper eqs. 19–21), heading frame, relative.

For a batch of predicted control points U_θ float[B, M, m+1, n] and the recorded expert
data (:mod:`pilot.data.dataset` keys):

- ``imitation``: Smooth-L1(U_θ − U_e), mean over elements (m);
- ``lower`` (λ_c1): ReLU(v_min − hᵀ v_j) on every free velocity control point v_j = (A_d U)_j,
  the linearised minimum-speed bound along the recorded heading h (the fixed-wing's; zero
  for the quadrotor, whose polytopes are symmetric and bound both sides in ``upper``);
- ``upper`` (λ_c2): ReLU(N v_j − b_v) and ReLU(N a_j − b_a), the velocity and acceleration
  control points against the recorded polytope facets;
- ``continuity`` (λ_c3): ‖A_c U_θ − c‖₁ with c from the expert's initial state (its plan
  satisfies A_c U_e = c), i.e. initial position, velocity, acceleration and C² junctions;
- ``obstacle`` (λ_c4): ReLU(o − nᵀ S_i U_θ) on the recorded half-spaces at the H sample
  times (unused slots have n = 0, o = 0 and cost nothing).

Each constraint term is a mean over its entries, so it is zero exactly when U_θ satisfies
every constraint. Velocity and acceleration residuals are expressed as the control-point
displacements that cause them (× T_s/m and × T_s²/(m(m−1)), metres), so that every term
is in metres like the imitation term: in raw m/s² the acceleration rows (80 × the
control-point error) drowned the imitation gradient and the network learnt nothing.

For ``pilot-a`` the imitation is on the H acceleration commands and the constraint terms
are not used (the plan is formed after the network).
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from pilot.geometry.bezier import BezierBasis
from pilot.geometry.bezier_torch import TorchBezierMaps
from pilot.policy.config import LossWeights, PolicyConfig

TERMS = ("imitation", "lower", "upper", "continuity", "obstacle")


class PilotLoss:
    """Callable: ``loss(prediction, batch) -> (total, {term: value})``; its constant tensors
    live on ``device`` (the batch's)."""

    def __init__(self, config: PolicyConfig, weights: LossWeights,
                 velocity_bound: np.ndarray, acceleration_bound: np.ndarray,
                 min_speed: float, device: torch.device | str = "cpu") -> None:
        self.config, self.weights = config, weights
        basis = BezierBasis(config.degree, config.segments, config.segment_duration_s,
                            config.plan_dim)
        horizon = config.segments * config.segment_duration_s
        times = np.arange(1, config.horizon_samples + 1) * horizon / config.horizon_samples
        self.maps = TorchBezierMaps(basis, times, device=device)
        self.velocity_bound = torch.as_tensor(velocity_bound, dtype=torch.float32, device=device)
        self.acceleration_bound = torch.as_tensor(acceleration_bound, dtype=torch.float32,
                                                  device=device)
        self.min_speed = float(min_speed)
        # residuals of the d-th derivative as control-point displacements (m): × T_s^d / m!/(m−d)!
        m, T_s = config.degree, config.segment_duration_s
        self.scale = (1.0, T_s / m, T_s**2 / (m * (m - 1)))
        orders = torch.arange(3 * config.segments) % 3
        self.continuity_scale = torch.tensor(self.scale)[orders].repeat_interleave(
            config.plan_dim).to(device)  # [3n·M], the row order of A_c

    def constraint_terms(self, points: torch.Tensor, batch: dict[str, torch.Tensor]
                         ) -> dict[str, torch.Tensor]:
        """The four constraint residual terms of ``points`` float[B, M, m+1, n]."""
        maps = self.maps
        velocity = maps.derivative_points(points, 1)  # [B, M·m, n]
        acceleration = maps.derivative_points(points, 2)  # [B, M·(m−1), n]
        # the first two velocity points are fixed by the initial state: bounds apply from j=2
        headings = batch["headings_h"]  # [B, J, n]
        free = velocity[:, 2:2 + headings.shape[1]]
        lower = F.relu(self.min_speed * headings.norm(dim=-1)
                       - (headings * free).sum(-1)).mean(-1) * self.scale[1]
        upper_v = F.relu(torch.einsum("bfn,bjn->bjf", batch["velocity_normals_h"], velocity)
                         - self.velocity_bound).mean((-1, -2)) * self.scale[1]
        upper_a = F.relu(torch.einsum("bfn,bjn->bjf", batch["acceleration_normals_h"],
                                      acceleration) - self.acceleration_bound).mean((-1, -2))
        upper_a = upper_a * self.scale[2]
        expert = batch["control_points_h"]
        p0 = expert[:, 0, 0]
        v0 = maps.derivative_points(expert, 1)[:, 0]
        a0 = maps.derivative_points(expert, 2)[:, 0]
        residual = maps.continuity_residual(points, p0, v0, a0) * self.continuity_scale
        continuity = residual.abs().mean(-1)
        positions = maps.sample(points)  # [B, H, n]
        margin = (batch["halfspace_offsets_h"]
                  - torch.einsum("bhkn,bhn->bhk", batch["halfspace_normals_h"], positions))
        obstacle = F.relu(margin).mean((-1, -2))
        return {"lower": lower.mean(), "upper": (upper_v + upper_a).mean(),
                "continuity": continuity.mean(), "obstacle": obstacle.mean()}

    def __call__(self, prediction: torch.Tensor, batch: dict[str, torch.Tensor]
                 ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        if self.config.target == "acceleration":
            imitation = F.smooth_l1_loss(prediction, batch["accel_cmd_h"])
            return imitation, {"imitation": imitation}
        terms = {"imitation": F.smooth_l1_loss(prediction, batch["control_points_h"]),
                 **self.constraint_terms(prediction, batch)}
        w = self.weights
        total = (terms["imitation"] + w.lower * terms["lower"] + w.upper * terms["upper"]
                 + w.continuity * terms["continuity"] + w.obstacle * terms["obstacle"])
        return total, terms
