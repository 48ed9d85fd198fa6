"""Geometry ready to draw: plain numpy arrays in world coordinates, no GL, no trimesh.

A ``Mesh`` is a tuple of ``Surface``s, one per material and kind. Arrays:
positions (N, 3) float64 world; normals (N, 3) float64 unit; indices (M, 3) uint32 into the
surface's own vertices, counter-clockwise seen from the front; uvs (N, 2) float32 or None;
colors (N, 3) float64 linear RGB (multiplies k_d) or None.

A surface's ``kind`` is ``triangles``, or ``points`` (a point cloud: indices (N, 1), one per
point, drawn as lit round points; normals zero where the file gave none, and the sphere's
then) or ``lines`` (a line set: indices (M, 2), a segment each, drawn unlit in k_d times the
vertex colours).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from phongview.geometry.topology import extent, is_closed
from phongview.scene.data import DEFAULT_MATERIAL, Material

#: The stray-vertex rule of ``Mesh.view_bounds`` applies from this many vertices on: its
#: 1st and 99th percentiles then leave out at least one vertex at each end (on fewer, they
#: are the extreme vertices themselves, or collapse a triangle's box to a point).
OUTLIER_MIN_VERTICES = 101


WRAP_MODES = ("repeat", "clamp", "mirror")
SURFACE_KINDS = ("triangles", "points", "lines")
#: A point cloud's spheres: this many times its spacing in radius, at most this fraction of
#: its diagonal (``Surface.point_radius``).
POINT_RADIUS_SPACING = 0.75
POINT_RADIUS_EXTENT = 0.05
#: Clouds of up to this many points are framed with their spheres (each point's six extreme
#: points), not just their centres: on larger ones a sphere is a speck of the whole.
FRAMED_SPHERES = 100_000


@dataclass(frozen=True, eq=False)
class Texture:
    """A diffuse map: (H, W, 4) uint8, sRGB-encoded, row 0 at the top of the image.

    ``wrap``: (u, v) modes outside [0, 1], each repeat | clamp (to the edge texel) | mirror
    (mirrored repeat); one name sets both.
    """

    image: np.ndarray
    wrap: tuple[str, str] | str = ("repeat", "repeat")

    def __post_init__(self) -> None:
        wrap = (self.wrap, self.wrap) if isinstance(self.wrap, str) else tuple(self.wrap)
        if len(wrap) != 2 or any(w not in WRAP_MODES for w in wrap):
            raise ValueError(f"Texture.wrap: expected (u, v) in {WRAP_MODES}, got {self.wrap!r}")
        object.__setattr__(self, "wrap", wrap)

    @property
    def wrap_uv(self) -> tuple[str, str]:
        """``wrap`` as the (u, v) pair it always is after construction."""
        assert isinstance(self.wrap, tuple)
        return self.wrap


@dataclass(frozen=True, eq=False)
class Surface:
    """Triangles of one material: the vertices' positions, normals (and UVs, colours),
    the index triples, and the texture, if any."""

    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    material: Material  # resolved on creation: no None fields (DEFAULT_MATERIAL fills them)
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    texture: Texture | None = None
    distinct_positions: bool = False  # no two vertices share a position (known at load)
    enclosed_volume: float | None = None  # signed, where the normals pass gave it (see is_closed)
    zero_area_faces: int = 0  # faces with no area (corners on one line), counted at load
    kind: str = "triangles"   # | points | lines (SURFACE_KINDS)
    #: (N,) float64 0..1: the vertex colours' alpha, multiplying the opacity (None: all 1)
    alphas: np.ndarray | None = None
    #: the texture's alpha multiplies the opacity (a glTF material's blend or mask mode)
    texture_alpha: bool = False
    #: points: the file gave each point a normal (lit with it; else as a sphere)
    point_normals: bool = False

    def __post_init__(self) -> None:
        if self.kind not in SURFACE_KINDS:
            raise ValueError(f"Surface.kind: expected one of {SURFACE_KINDS}, got {self.kind!r}")
        # A material with unset fields is completed here, where the surface is made, not left
        # to fail inside the renderer and the reference (a texture or colours stand for
        # k_d = 1, as the readers resolve them).
        material = self.material
        if not isinstance(material, Material):
            raise TypeError(f"Surface.material: expected a Material, got {material!r}")
        if (self.texture is not None or self.colors is not None) and material.diffuse is None:
            material = Material(diffuse=(1.0, 1.0, 1.0)).over(material)
        object.__setattr__(self, "material", material.over(DEFAULT_MATERIAL))

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0]) if self.kind == "triangles" else 0

    @property
    def element_count(self) -> int:
        """Its triangles, points or segments."""
        return int(self.indices.shape[0])

    @functools.cached_property
    def spacing(self) -> float:
        """A point cloud's typical spacing: the median distance from a point to its nearest
        neighbour (over a sample of at most 20,000 points), 0 for a single point."""
        from phongview.geometry.topology import nearest_spacing

        return nearest_spacing(self.positions[self.indices[:, 0]])

    @functools.cached_property
    def point_radius(self) -> float:
        """A point cloud's points, drawn as spheres: ``POINT_RADIUS_SPACING`` times its
        spacing, so that a sampled surface shows no holes, but at most
        ``POINT_RADIUS_EXTENT`` of its diagonal (a sparse cloud's few points are not balls
        as large as the cloud)."""
        lo, hi = extent(self.positions)
        return min(POINT_RADIUS_SPACING * self.spacing,
                   POINT_RADIUS_EXTENT * float(np.linalg.norm(hi - lo)))

    @functools.cached_property
    def closed(self) -> bool:
        """Watertight, consistently wound and wound outward (``topology.is_closed``)."""
        if self.kind != "triangles":
            return False
        return is_closed(self.positions, self.indices, distinct_positions=self.distinct_positions,
                         enclosed_volume=self.enclosed_volume)


@dataclass(frozen=True, eq=False)
class Mesh:
    """A loaded model: its surfaces, its name, and what loading it had to say."""

    surfaces: tuple[Surface, ...]
    name: str = "mesh"
    warnings: tuple[str, ...] = field(default=())

    @property
    def triangle_count(self) -> int:
        return sum(s.triangle_count for s in self.surfaces)

    @property
    def triangle_surfaces(self) -> tuple[Surface, ...]:
        """The surfaces of triangles (what the reference, picks and simplification take)."""
        return tuple(s for s in self.surfaces if s.kind == "triangles")

    def described(self) -> str:
        """What it holds, in words: "5,856 triangles", "101 points (a point cloud)"."""
        parts = []
        for kind, word, what in (("triangles", "triangle", ""), ("points", "point",
                                                                  " (a point cloud)"),
                                 ("lines", "line segment", " (lines)")):
            count = sum(s.element_count for s in self.surfaces if s.kind == kind)
            if count:
                parts.append(f"{count:,} {word}{'' if count == 1 else 's'}{what}")
        return ", ".join(parts) or "nothing"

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
        box, that central box is used, so the bulk of the mesh is what shows. The rule needs
        ``OUTLIER_MIN_VERTICES`` vertices to mean anything (on a triangle the percentiles
        are the corners themselves) and never gives a box of zero size.
        """
        full = self.bounds
        count = sum(len(s.positions) for s in self.surfaces)
        if count < OUTLIER_MIN_VERTICES:
            return full
        extent_full = float(np.linalg.norm(full[1] - full[0]))
        step = max(1, count // 100_000)
        sample = np.concatenate([s.positions[::step] for s in self.surfaces])  # no full copy
        core = _central_box(sample)
        core_size = float(np.linalg.norm(core[1] - core[0]))
        if 0.0 < core_size < 1e-3 * extent_full:
            return core
        return full

    @functools.cached_property
    def view_points(self) -> np.ndarray:
        """(K, 3) float64: the drawn vertices inside ``view_bounds``, which the automatic
        camera fits (all of them: a sample could leave one outside the image)."""
        lo, hi = self.view_bounds
        trimmed = not np.array_equal(self.view_bounds, self.bounds)
        parts = []
        for surface in self.surfaces:
            drawn = _drawn(surface)
            if trimmed:
                drawn = drawn[np.all((drawn >= lo) & (drawn <= hi), axis=1)]
            if surface.kind == "points" and len(drawn) <= FRAMED_SPHERES:
                r = surface.point_radius
                drawn = np.concatenate([drawn + offset for offset in np.r_[np.eye(3),
                                                                          -np.eye(3)] * r])
            parts.append(drawn)
        return np.concatenate(parts)

    @functools.cached_property
    def closed(self) -> bool:
        """Seen from outside its bounds, only front faces can show: every surface is
        watertight and wound outward (what makes back-face culling change no pixel)."""
        return all(s.closed for s in self.surfaces)


def _central_box(points: np.ndarray) -> np.ndarray:
    """(2, 3): the 1st and 99th percentile per axis, as order statistics (np.percentile
    would import numpy.ma, 10 ms of a one-shot render)."""
    low, high = int(0.01 * (len(points) - 1)), int(0.99 * (len(points) - 1))
    ranked = [np.partition(points[:, k], (low, high)) for k in range(points.shape[1])]
    return np.array([[r[low] for r in ranked], [r[high] for r in ranked]])


def _drawn(surface: Surface) -> np.ndarray:
    """(K, 3): the vertices the triangles use (a mask, not a 3x gather)."""
    used = np.zeros(len(surface.positions), dtype=bool)
    used[surface.indices.ravel()] = True
    return surface.positions if used.all() else surface.positions[used]


def _drawn_bounds(surface: Surface) -> tuple[np.ndarray, np.ndarray]:
    """Min and max over the vertices the triangles use."""
    return extent(_drawn(surface))
