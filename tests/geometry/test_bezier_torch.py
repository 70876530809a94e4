import numpy as np
import pytest
import torch

from pilot.geometry.bezier import BezierBasis, PiecewiseBezier
from pilot.geometry.bezier_torch import TorchBezierMaps

TIMES = np.arange(1, 16) * 0.1  # H = 15 samples every 0.1 s


@pytest.mark.parametrize("dim", [2, 3])
def test_torch_maps_agree_with_numpy(dim):
    basis = BezierBasis(5, 3, 0.5, dim)
    maps = TorchBezierMaps(basis, TIMES, dtype=torch.float64)
    rng = np.random.default_rng(dim)
    points = rng.normal(size=(4, *basis.shape))  # a batch of 4
    tensor = torch.as_tensor(points)
    for b in range(4):
        curve = PiecewiseBezier(points[b], 0.5)
        for order in range(3):
            np.testing.assert_allclose(maps.sample(tensor, order)[b].numpy(),
                                       curve.derivative(TIMES, order), atol=1e-12)
            numpy_points = basis.derivative_map(order) @ curve.stacked
            np.testing.assert_allclose(maps.derivative_points(tensor, order)[b].numpy().ravel(),
                                       numpy_points, atol=1e-12)
        p0, v0, a0 = rng.normal(size=(3, dim))
        a_c, c = basis.continuity_map(p0, v0, a0)
        residual = maps.continuity_residual(tensor[b:b + 1], *(torch.as_tensor(x)[None]
                                                                for x in (p0, v0, a0)))
        np.testing.assert_allclose(residual[0].numpy(), a_c @ curve.stacked - c, atol=1e-12)


def test_torch_maps_are_differentiable_and_float32_by_default():
    basis = BezierBasis()
    maps = TorchBezierMaps(basis, TIMES)
    points = torch.zeros((2, *basis.shape), requires_grad=True)
    loss = maps.sample(points, 2).square().sum() + maps.derivative_points(points, 1).sum()
    loss.backward()
    assert points.grad is not None and points.grad.dtype == torch.float32


def test_wrong_shape_is_refused():
    maps = TorchBezierMaps(BezierBasis(), TIMES)
    with pytest.raises(ValueError, match="control points"):
        maps.sample(torch.zeros((2, 3, 5, 3)))
