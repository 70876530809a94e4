"""Obstacle primitives and arenas (docs/design.md §5): exact SDF, ray casting, surface sampling."""

from pilot.world.arena import PLATFORMS, Arena, Bounds
from pilot.world.arenas import arena_names, make_arena
from pilot.world.primitives import Box, Cylinder, Primitive

__all__ = ["PLATFORMS", "Arena", "Bounds", "Box", "Cylinder", "Primitive", "arena_names",
           "make_arena"]
