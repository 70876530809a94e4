"""Depth rendering and SDF speed: PILOT's exact ray caster against Embree on meshes.

Renders the quadrotor Dense arena (seed 0) from poses along the start → goal line, facing
the goal, at 48×80, 64×112 and 240×424, side by side in one run with Embree (trimesh +
embreex on meshes of the same primitives, 64-gon cylinders), and times the signed distance
at one point (the episode loop's per-physics-step call) and at 10 000 points.

    python benchmarks/bench_depth.py [--repeats 30] [--out benchmarks/results/bench_depth.json]

Reports medians over poses × repeats, rays per second and the ratio to Embree, and the
mesh error of Embree's depth against the exact one.
"""

from __future__ import annotations

import argparse

import numpy as np
import trimesh

from common import machine, median_ms, write_result
from pilot.geometry.frames import look_at
from pilot.sensors import DepthCamera
from pilot.world import Box, Cylinder, make_arena

RESOLUTIONS = [(48, 80), (64, 112), (240, 424)]
CYLINDER_SECTIONS = 64


def arena_mesh(arena) -> trimesh.Trimesh:
    meshes = []
    for o in arena.obstacles:
        if isinstance(o, Cylinder):
            ends = np.stack([o.center - o.axis * o.height / 2, o.center + o.axis * o.height / 2])
            meshes.append(trimesh.creation.cylinder(o.radius, segment=ends,
                                                    sections=CYLINDER_SECTIONS))
        elif isinstance(o, Box):
            transform = np.eye(4)
            transform[:3, :3], transform[:3, 3] = o.rotation, o.center
            meshes.append(trimesh.creation.box(o.size, transform))
    return trimesh.util.concatenate(meshes)


def free_poses(arena, count: int):
    out = []
    for x in np.linspace(0.0, 17.0, 4 * count):
        p = arena.start + (x / 20.0) * (arena.goal - arena.start)
        if arena.sdf(p[None])[0] > 0.3:
            out.append((p, look_at(arena.goal - p)))
    step = max(1, len(out) // count)
    return out[::step][:count]


def bench_resolution(arena, mesh, height, width, poses, repeats):
    camera = DepthCamera(height, width)
    intersector = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    ours, ours_noise, embree, errors = [], [], [], []
    rng = np.random.default_rng(0)
    for p, r in poses:
        origin, dirs = camera.pixel_rays(p, r)
        r_wo = camera.pose(p, r)[1]
        origins = np.repeat(origin[None], len(dirs), axis=0)

        def embree_depth(origins=origins, dirs=dirs, origin=origin, r_wo=r_wo):
            loc, ray, _ = intersector.intersects_location(origins, dirs, multiple_hits=False)
            z = np.full(len(dirs), camera.max_range_m)
            z[ray] = (loc - origin) @ r_wo[:, 2]
            return np.minimum(z, camera.max_range_m)

        ours.append(median_ms(lambda p=p, r=r: camera.render(arena, p, r), repeats))
        noisy = lambda p=p, r=r, rng=rng: camera.render(arena, p, r, rng)  # noqa: E731
        ours_noise.append(median_ms(noisy, repeats))
        embree.append(median_ms(embree_depth, max(3, repeats // 3)))
        exact = camera.render(arena, p, r).reshape(-1)
        mesh_z = embree_depth()
        both = (exact > 0) & (exact < camera.max_range_m) & (mesh_z < camera.max_range_m)
        errors.append(float(np.abs(exact[both] - mesh_z[both]).max()) if both.any() else 0.0)
    pixels = height * width
    ours_ms, embree_ms = float(np.median(ours)), float(np.median(embree))
    return {
        "resolution": f"{height}x{width}",
        "pilot_render_ms": ours_ms,
        "pilot_render_with_noise_ms": float(np.median(ours_noise)),
        "embree_ms": embree_ms,
        "pilot_rays_per_s": pixels / ours_ms * 1e3,
        "embree_rays_per_s": pixels / embree_ms * 1e3,
        "speedup_vs_embree": embree_ms / ours_ms,
        "embree_mesh_max_abs_depth_error_m": max(errors),
    }


def bench_sdf(arena, repeats):
    rng = np.random.default_rng(0)
    one = arena.start[None].copy()
    many = rng.uniform(arena.bounds.lo, arena.bounds.hi, (10_000, 3))
    return {
        "sdf_1_point_us": median_ms(lambda: arena.sdf(one), repeats * 20) * 1e3,
        "sdf_10000_points_ms": median_ms(lambda: arena.sdf(many), repeats),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--poses", type=int, default=10)
    parser.add_argument("--out", default="benchmarks/results/bench_depth.json")
    args = parser.parse_args()
    arena = make_arena("quadrotor", "dense", 0)
    mesh = arena_mesh(arena)
    poses = free_poses(arena, args.poses)
    result = {
        "benchmark": "bench_depth",
        "command": "python benchmarks/bench_depth.py " + f"--repeats {args.repeats} "
                   f"--poses {args.poses}",
        "arena": "quadrotor/dense seed 0", "obstacles": len(arena.obstacles),
        "poses": len(poses), "mesh_triangles": len(mesh.faces),
        "machine": {**machine(), "trimesh": trimesh.__version__},
        "depth": [bench_resolution(arena, mesh, h, w, poses, args.repeats)
                  for h, w in RESOLUTIONS],
        "sdf": bench_sdf(arena, args.repeats),
    }
    write_result(result, args.out)


if __name__ == "__main__":
    main()
