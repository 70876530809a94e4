"""Bézier trajectories and frames. Imports nothing else from ``pilot`` (and no torch:
``pilot.geometry.bezier_torch`` holds the torch backend)."""

from pilot.geometry.bezier import BezierBasis, PiecewiseBezier, bernstein, de_casteljau

__all__ = ["BezierBasis", "PiecewiseBezier", "bernstein", "de_casteljau"]
