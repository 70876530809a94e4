"""Each constraint term is zero on a feasible target and positive on a violating one."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pilot.geometry.bezier import BezierBasis
from pilot.geometry.polytope import inner_polytope
from pilot.policy.config import LossWeights, PolicyConfig
from pilot.policy.loss import PilotLoss
from pilot.policy.model import PilotPolicy

BASIS = BezierBasis(5, 3, 0.5, 3)
TIMES = np.arange(1, 16) * 0.1


def straight(velocity) -> torch.Tensor:
    """Control points of p(t) = v t, [1, 3, 6, 3]."""
    t = (np.arange(3)[:, None] + np.arange(6)[None] / 5) * 0.5
    return torch.tensor(t[..., None] * np.asarray(velocity, float), dtype=torch.float32)[None]


def batch_for(points: torch.Tensor, min_speed: float = 0.0, heading=(0, 0, 0)):
    normals, bounds = inner_polytope(3, 8, 0.35)
    F = len(normals)
    # one obstacle half-space per sample: y ≥ −1 (a wall at y = −1 − d_s, say)
    hs_normals = torch.zeros(1, 15, 10, 3)
    hs_normals[:, :, 0, 1] = 1.0
    hs_offsets = torch.zeros(1, 15, 10)
    hs_offsets[:, :, 0] = -1.0
    batch = {"control_points_h": points,
             "velocity_normals_h": torch.tensor(normals, dtype=torch.float32)[None],
             "acceleration_normals_h": torch.tensor(normals, dtype=torch.float32)[None],
             "halfspace_normals_h": hs_normals, "halfspace_offsets_h": hs_offsets,
             "headings_h": torch.tensor(heading, dtype=torch.float32).expand(1, 13, 3)}
    assert batch["velocity_normals_h"].shape == (1, F, 3)
    loss = PilotLoss(PolicyConfig(), LossWeights(), 3.0 * bounds, 4.0 * bounds, min_speed)
    return loss, batch


def test_every_term_is_zero_on_a_feasible_target():
    points = straight([2.0, 0.0, 0.0])
    loss, batch = batch_for(points, min_speed=1.0, heading=(1, 0, 0))
    total, terms = loss(points, batch)
    assert set(terms) == {"imitation", "lower", "upper", "continuity", "obstacle"}
    for name, value in terms.items():
        assert float(value) == pytest.approx(0.0, abs=1e-6), name
    assert float(total) == pytest.approx(0.0, abs=1e-6)


def test_each_term_is_positive_on_its_violation():
    expert = straight([2.0, 0.0, 0.0])
    loss, batch = batch_for(expert, min_speed=1.0, heading=(1, 0, 0))
    cases = {
        "upper": straight([6.0, 0.0, 0.0]),  # twice the speed bound
        "lower": straight([0.5, 0.0, 0.0]),  # below the minimum speed along the heading
        "obstacle": straight([2.0, -3.0, 0.0]) * torch.tensor([0.3, 1.0, 1.0]),  # y < −1
        "continuity": expert + torch.tensor([0.0, 0.0, 0.5]),  # starts off the vehicle
    }
    for name, points in cases.items():
        _, terms = loss(points, batch)
        assert float(terms[name]) > 1e-3, name
    # a kink at a junction breaks C² but no bound
    kinked = expert.clone()
    kinked[0, 1, 1] += torch.tensor([0.0, 0.05, 0.0])
    _, terms = loss(kinked, batch)
    assert float(terms["continuity"]) > 0


def test_the_expert_targets_of_a_real_store_nearly_satisfy_their_constraints(small_store):
    from pilot.data.dataset import DemoDataset

    ds = DemoDataset(small_store)
    items = [ds[i] for i in range(0, len(ds), 9)]
    batch = {k: torch.stack([it[k] for it in items]) for k in items[0]}
    loss = PilotLoss(PolicyConfig(), LossWeights(), ds.bounds["velocity"],
                     ds.bounds["acceleration"], ds.bounds["min_speed"])
    _, terms = loss(batch["control_points_h"], batch)
    assert float(terms["imitation"]) == 0.0
    assert float(terms["lower"]) == 0.0
    assert float(terms["upper"]) < 1e-3  # OSQP's tolerance
    assert float(terms["continuity"]) < 1e-4
    # the obstacle term is soft for the expert too (its slack): small, not zero
    assert float(terms["obstacle"]) < 0.05


# --- pilot-a: imitation of the acceleration commands ---------------------------------------
def smooth_l1_by_hand(prediction: np.ndarray, target: np.ndarray) -> float:
    """Huber with β = 1, averaged over every element (the paper's imitation term)."""
    x = np.abs(prediction - target)
    return float(np.mean(np.where(x < 1.0, 0.5 * x**2, x - 0.5)))


def acceleration_loss(weights: LossWeights | None = None) -> PilotLoss:
    _, bounds = inner_polytope(3, 8, 0.35)
    return PilotLoss(PolicyConfig.from_variant("pilot-a"), weights or LossWeights(),
                     3.0 * bounds, 4.0 * bounds, 0.0)


def acceleration_batch(seed: int = 0) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Two samples of H = 15 accelerations; errors both under and over β = 1."""
    g = torch.Generator().manual_seed(seed)
    target = torch.randn(2, 15, 3, generator=g) * 2.0
    prediction = target + torch.randn(2, 15, 3, generator=g) * 1.5
    return prediction, {"accel_cmd_h": target}


def test_acceleration_loss_is_the_smooth_l1_of_the_commands():
    loss = acceleration_loss()
    prediction, batch = acceleration_batch()
    error = (prediction - batch["accel_cmd_h"]).abs()
    assert bool((error < 1).any()) and bool((error > 1).any())  # both branches of Huber
    total, terms = loss(prediction, batch)
    expected = smooth_l1_by_hand(prediction.numpy(), batch["accel_cmd_h"].numpy())
    assert float(total) == pytest.approx(expected, rel=1e-5)
    assert set(terms) == {"imitation"}  # no constraint terms: the plan is formed later
    assert float(terms["imitation"]) == float(total)
    # the constraint weights do not enter, and the batch needs no constraint data
    heavy = acceleration_loss(LossWeights(lower=100.0, upper=100.0, continuity=100.0,
                                          obstacle=100.0))
    assert float(heavy(prediction, batch)[0]) == float(total)


def test_acceleration_loss_is_zero_only_at_the_target():
    loss = acceleration_loss()
    _, batch = acceleration_batch()
    total, _ = loss(batch["accel_cmd_h"].clone(), batch)
    assert float(total) == 0.0
    nudged = batch["accel_cmd_h"].clone()
    nudged[1, 7, 2] += 0.1
    assert float(loss(nudged, batch)[0]) == pytest.approx(0.5 * 0.1**2 / 90, rel=1e-3)


def test_acceleration_loss_gradients_reach_the_network():
    torch.manual_seed(0)
    config = PolicyConfig.from_variant("pilot-a", encoder_width=4, tcn_channels=16,
                                       mlp_hidden=32)
    model = PilotPolicy(config)
    prediction, batch = acceleration_batch()
    # the gradient with respect to the prediction: clamp(error, −1, 1) / elements
    leaf = prediction.clone().requires_grad_(True)
    acceleration_loss()(leaf, batch)[0].backward()
    error = (prediction - batch["accel_cmd_h"]).numpy()
    np.testing.assert_allclose(leaf.grad.numpy(), np.clip(error, -1, 1) / error.size,
                               rtol=1e-5, atol=1e-9)
    # ... and through the network to its first layer
    g = torch.Generator().manual_seed(1)
    depth = torch.rand(2, config.history, config.depth_height, config.depth_width,
                       generator=g) * 7
    out = model(depth, torch.randn(2, config.history, 3, generator=g),
                torch.randn(2, 3, generator=g))
    assert out.shape == batch["accel_cmd_h"].shape
    total, _ = acceleration_loss()(out, batch)
    total.backward()
    for name in ("encoder.0.weight", "mlp.4.weight"):
        grad = dict(model.named_parameters())[name].grad
        assert grad is not None and float(grad.abs().sum()) > 0, name
