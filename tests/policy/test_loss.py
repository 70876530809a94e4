"""Each constraint term is zero on a feasible target and positive on a violating one."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from pilot.expert.polytope import inner_polytope  # noqa: E402
from pilot.geometry.bezier import BezierBasis  # noqa: E402
from pilot.policy.config import LossWeights, PolicyConfig  # noqa: E402
from pilot.policy.loss import PilotLoss  # noqa: E402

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
