"""The Bézier maps of :mod:`pilot.geometry.bezier` as torch tensors, for training.

Every tensor is converted from the numpy matrix of a :class:`BezierBasis`, so the two
backends share one source of numbers. Control points are batched:
``control_points: float[B, M, m+1, n]`` (metres).
"""

from __future__ import annotations

import numpy as np
import torch

from pilot.geometry.bezier import BezierBasis


class TorchBezierMaps:
    """Torch versions of the sampling, derivative and continuity maps of one basis.

    Args:
        basis: the trajectory shape.
        sample_times: float[H] seconds at which ``sample`` evaluates the curve.
        dtype, device: of every tensor.
    """

    def __init__(
        self,
        basis: BezierBasis,
        sample_times: np.ndarray,
        dtype: torch.dtype = torch.float32,
        device: torch.device | str = "cpu",
    ) -> None:
        self.basis = basis
        self.sample_times = np.asarray(sample_times, dtype=float)

        def tensor(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(a, dtype=dtype, device=device)

        # Scalar maps: applied per coordinate, which is the Kronecker lift without its zeros.
        self.sampling = [tensor(basis.scalar_sampling_matrix(self.sample_times, d))
                         for d in range(3)]  # [H, M(m+1)] each
        self.derivative = [tensor(basis.scalar_derivative_map(d)) for d in range(3)]
        zero = np.zeros(basis.dim)
        a_c, _ = basis.continuity_map(zero, zero, zero)
        self.continuity = tensor(a_c)  # [3nM, M(m+1)n]

    def _points(self, control_points: torch.Tensor) -> torch.Tensor:
        b = self.basis
        if tuple(control_points.shape[-3:]) != b.shape:
            raise ValueError(f"control points must be [B, {b.shape}], got "
                             f"{tuple(control_points.shape)}")
        return control_points.reshape(*control_points.shape[:-3], b.num_points, b.dim)

    def sample(self, control_points: torch.Tensor, order: int = 0) -> torch.Tensor:
        """``order``-th derivative at the sample times: float[B, H, n]."""
        return self.sampling[order] @ self._points(control_points)

    def derivative_points(self, control_points: torch.Tensor, order: int) -> torch.Tensor:
        """``A_d U`` reshaped: float[B, M·(m+1-d), n] (m/s for d = 1, m/s² for d = 2)."""
        return self.derivative[order] @ self._points(control_points)

    def continuity_residual(
        self,
        control_points: torch.Tensor,
        position0: torch.Tensor,
        velocity0: torch.Tensor,
        acceleration0: torch.Tensor,
    ) -> torch.Tensor:
        """``A_c U − c``: float[B, 3n·M]; the initial state tensors are float[B, n]."""
        stacked = self._points(control_points).flatten(-2)
        residual = stacked @ self.continuity.T
        n = self.basis.dim
        initial = torch.cat([position0, velocity0, acceleration0], dim=-1)
        return torch.cat([residual[..., : 3 * n] - initial, residual[..., 3 * n :]], dim=-1)
