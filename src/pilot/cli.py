"""The ``pilot`` command line: thin shells over importable functions.

Every subcommand reports bad input as one line ``pilot: error: …`` and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pilot.world import PLATFORMS, Arena, make_arena


@dataclass(frozen=True)
class ArenaOutputs:
    """What ``pilot arena`` wrote."""

    arena_json: Path
    top_view_png: Path
    depth_png: Path


def write_arena(platform: str, name: str, seed: int, out_dir: str | Path,
                noise: bool = True) -> ArenaOutputs:
    """Generate an arena and write ``arena.json``, ``top_view.png`` and ``depth.png`` (the
    depth image from the start pose, looking at the goal; stereo noise seeded by ``seed``)."""
    from pilot.geometry.frames import look_at
    from pilot.sensors import DepthCamera
    from pilot.viz import plot_depth, plot_top_view

    arena = make_arena(platform, name, seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    camera = DepthCamera.for_platform(platform)
    rng = np.random.default_rng(seed) if noise else None
    depth = camera.render(arena, arena.start, look_at(arena.goal - arena.start), rng)
    h, w = camera.shape
    title = (f"{platform}/{name} seed {seed}: depth at the start, facing the goal "
             f"({h}×{w}{', noise on' if noise else ''})")
    return ArenaOutputs(arena.save(out / "arena.json"), plot_top_view(arena, out / "top_view.png"),
                        plot_depth(depth, camera.max_range_m, out / "depth.png", title))


def _cmd_arena(args: argparse.Namespace) -> int:
    outputs = write_arena(args.platform, args.name, args.seed, args.out, noise=not args.no_noise)
    arena = Arena.load(outputs.arena_json)
    print(f"{arena}: wrote {outputs.arena_json}, {outputs.top_view_png}, {outputs.depth_png}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pilot", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    arena = sub.add_parser("arena", help="generate an arena: JSON, top view and depth image")
    arena.add_argument("--platform", default="quadrotor", help=f"one of {', '.join(PLATFORMS)}")
    arena.add_argument("--name", default="dense", help="arena name (e.g. dense, narrow_gap)")
    arena.add_argument("--seed", type=int, default=0)
    arena.add_argument("--out", default="out/arena", help="output directory")
    arena.add_argument("--no-noise", action="store_true", help="render the depth noise-free")
    arena.set_defaults(func=_cmd_arena)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as err:
        print(f"pilot: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
