"""Triangle geometry ready to draw: plain numpy arrays in world coordinates, no GL, no trimesh.

A ``Mesh`` is a tuple of ``Surface``s, one per material. Arrays:
positions (N, 3) float64 world; normals (N, 3) float64 unit; indices (M, 3) uint32 into the
surface's own vertices, counter-clockwise seen from the front; uvs (N, 2) float32 or None;
colors (N, 3) float64 linear RGB (multiplies k_d) or None.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .scene import Material


@dataclass(frozen=True, eq=False)
class Texture:
    """A diffuse map: (H, W, 4) uint8, sRGB-encoded, row 0 at the top of the image."""

    image: np.ndarray
    wrap: str = "repeat"  # repeat | clamp | mirror


@dataclass(frozen=True, eq=False)
class Surface:
    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    material: Material  # fully resolved: no None fields
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    texture: Texture | None = None

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])


@dataclass(frozen=True, eq=False)
class Mesh:
    surfaces: tuple[Surface, ...]
    name: str = "mesh"
    warnings: tuple[str, ...] = field(default=())

    @property
    def triangle_count(self) -> int:
        return sum(s.triangle_count for s in self.surfaces)

    @functools.cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64: the min and max corner over every drawn vertex."""
        corners = [_drawn_bounds(s) for s in self.surfaces]
        return np.array([np.min([c[0] for c in corners], axis=0),
                         np.max([c[1] for c in corners], axis=0)])

    @functools.cached_property
    def view_bounds(self) -> np.ndarray:
        """(2, 3) float64: what the camera frames and the depth range covers.

        ``bounds``, unless a few far-flung vertices dominate it (a corrupt file, a stray
        point): when the central 98% of the vertices, per axis, span under 1/1000 of the full
        box, that central box is used, so the bulk of the mesh is what shows.
        """
        full = self.bounds
        extent = float(np.linalg.norm(full[1] - full[0]))
        drawn = np.concatenate([s.positions for s in self.surfaces])
        sample = drawn[::max(1, len(drawn) // 100_000)]
        core = np.percentile(sample, [1.0, 99.0], axis=0)
        if float(np.linalg.norm(core[1] - core[0])) < 1e-3 * extent:
            return core
        return full

    @functools.cached_property
    def closed(self) -> bool:
        """Every edge is shared by exactly two faces with opposite directions (watertight)."""
        return all(is_closed(s.positions, s.indices) for s in self.surfaces)


def _drawn_bounds(surface: Surface) -> tuple[np.ndarray, np.ndarray]:
    """Min and max over the vertices the triangles use (a mask, not a 3x gather)."""
    used = np.zeros(len(surface.positions), dtype=bool)
    used[surface.indices.ravel()] = True
    drawn = surface.positions if used.all() else surface.positions[used]
    return drawn.min(axis=0), drawn.max(axis=0)


def is_closed(positions: np.ndarray, indices: np.ndarray) -> bool:
    """Watertight and consistently wound: each directed edge appears once, with its twin.

    The multiset of directed edges then equals that of the reversed edges: two sorts and a
    comparison, no per-edge search.
    """
    if len(indices) == 0:
        return False
    from .normals import position_groups

    tri = np.take(position_groups(positions), np.asarray(indices, dtype=np.intp))
    start, end = tri.ravel(), np.roll(tri, -1, axis=1).ravel()
    scale = np.int64(int(tri.max()) + 1)
    key = np.sort(start * scale + end)
    if np.any(key[1:] == key[:-1]):
        return False
    return bool(np.array_equal(key, np.sort(end * scale + start)))
