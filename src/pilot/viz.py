"""Figures of arenas and depth images (matplotlib, written to PNG)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon, Rectangle

from pilot.world import Arena, Box

FOOTPRINT_SPACING_M = 0.05


def _turn(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """z of (a − o) × (b − o): positive for a counter-clockwise turn."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Convex hull of float[N, 2] points, counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(np.round(points, 9), axis=0)
    if len(pts) < 3:
        return pts

    def half(seq: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and _turn(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def plot_top_view(arena: Arena, path: str | Path | None, ax=None):
    """Top view: obstacle footprints (their exact xy projections), bounds, start and goal.
    Written to ``path``; with ``path=None`` the open ``(figure, axes)`` are returned.
    ``ax``: draw into these axes instead of a new figure."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 6), dpi=120)
    else:
        fig = ax.figure
    lo, hi = arena.bounds.lo, arena.bounds.hi
    ax.add_patch(Rectangle(lo[:2], *(hi - lo)[:2], fill=False, ls="--", color="0.4",
                           label="flight region (bounds)"))
    spacing = FOOTPRINT_SPACING_M * (10.0 if arena.platform == "fixedwing" else 1.0)
    for obstacle in arena.obstacles:
        hull = convex_hull_2d(obstacle.surface_points(spacing)[:, :2])
        colour = "tab:brown" if isinstance(obstacle, Box) else "tab:blue"
        ax.add_patch(Polygon(hull, closed=True, color=colour, alpha=0.55, lw=0))
    ax.plot(*arena.start[:2], "o", color="tab:green", ms=9, label="start")
    ax.plot(*arena.goal[:2], "*", color="tab:red", ms=14, label="goal")
    margin = 0.03 * (hi - lo)
    ax.set_xlim(lo[0] - margin[0], hi[0] + margin[0])
    ax.set_ylim(lo[1] - margin[1], hi[1] + margin[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, world)")
    ax.set_ylabel("y (m, world)")
    ax.set_title(f"{arena.platform} / {arena.name}, seed {arena.seed}: "
                 f"{len(arena.obstacles)} obstacles; z ∈ [{lo[2]:g}, {hi[2]:g}] m")
    ax.legend(loc="upper right", fontsize=8)
    if path is None:
        return fig, ax
    return save_figure(fig, path)


def plot_depth(depth_m: np.ndarray, max_range_m: float, path: str | Path,
               title: str = "depth") -> Path:
    """A depth image (float[H, W] z-depth, m) with a colour bar; 0 (invalid) shows black."""
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    cmap = plt.get_cmap("viridis_r").with_extremes(under="black")
    image = ax.imshow(np.where(depth_m > 0, depth_m, -1.0), cmap=cmap, vmin=1e-6,
                      vmax=max_range_m, interpolation="nearest")
    fig.colorbar(image, ax=ax, label="z-depth (m)")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    return save_figure(fig, path)


def save_figure(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
