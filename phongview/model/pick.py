"""Picking: the surface point, triangle and nearest vertex that a pixel shows, and the
distance between two picked points.

The GL's depth buffer says roughly where the pixel's ray meets the surface; that point is
refined by intersecting the ray, in float64, with the triangles whose bounds lie within a
small tolerance of it (Moller-Trumbore), and taking the hit nearest the depth's. So the point
lies on the picked triangle to float64's precision, whatever the depth buffer's. A section
plane's cut-away side holds no surface.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from phongview.geometry.mesh import Mesh, Surface
from phongview.model.aids import clip_plane
from phongview.model.framing import scene_camera
from phongview.model.transforms import clip_from_world
from phongview.scene.data import Scene

Vec = tuple[float, float, float]
#: Candidate triangles lie within this fraction of the model's extent of the depth's point.
PICK_TOLERANCE = 1e-3


@dataclass(frozen=True)
class Pick:
    """What pixel (x, y) (row 0 at the top) shows: world-space values, indices within the
    mesh's surfaces taken in order (``triangle``) and within the surface (``vertex``)."""

    pixel: tuple[int, int]
    point: Vec
    triangle: int
    surface: int
    vertex: int            # the triangle's corner nearest the point, in its surface
    vertex_position: Vec
    vertex_distance: float
    #: the pixel shows the section's cap: ``point`` is where the ray meets the plane, and
    #: ``triangle`` the back face the cut shows there
    on_cap: bool = False

    def lines(self) -> list[str]:
        def v(values: tuple[float, ...]) -> str:
            return "(" + ", ".join(f"{c:.6g}" for c in values) + ")"

        cap = " on the section's cap" if self.on_cap else ""
        return [f"pick {self.pixel[0]},{self.pixel[1]}: point {v(self.point)}{cap}",
                f"triangle {self.triangle} (surface {self.surface}), nearest vertex "
                f"{self.vertex} at {v(self.vertex_position)}, {self.vertex_distance:.6g} away"]

    def record(self) -> dict[str, object]:
        return asdict(self)


def distance(a: Pick, b: Pick) -> float:
    """The distance between two picked points, in the model's units."""
    return float(np.linalg.norm(np.subtract(a.point, b.point)))


def pixel_ray(scene: Scene, mesh: Mesh, x: float, y: float) -> tuple[np.ndarray, np.ndarray]:
    """(eye, unit direction) of the ray through the centre of pixel (x, y), row 0 at the top."""
    width, height = scene.render.width, scene.render.height
    camera = scene_camera(scene, mesh.view_bounds, mesh.view_points)
    world_from_clip = np.linalg.inv(clip_from_world(camera, mesh.view_bounds, width, height))
    ndc = np.array([(x + 0.5) / width * 2 - 1, 1 - (y + 0.5) / height * 2, 1.0, 1.0])
    far = world_from_clip @ ndc
    eye = np.asarray(camera.position, dtype=np.float64)
    direction = far[:3] / far[3] - eye
    return eye, direction / np.linalg.norm(direction)


def ray_hits(eye: np.ndarray, direction: np.ndarray, corners: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """(t (T,), barycentrics (T, 3)) of the ray eye + t direction with each triangle
    (T, 3, 3), float64 (Moller-Trumbore; either winding); t is +inf where it misses."""
    a, e1, e2 = corners[:, 0], corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = eye - a
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ direction) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
    hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & np.isfinite(t)
    return np.where(hit, t, np.inf), np.stack([1 - u - v, u, v], axis=1)


def pick_at(scene: Scene, mesh: Mesh, x: int, y: int, depth: float) -> Pick | None:
    """The pick at pixel (x, y), given the camera-space ``depth`` the GL drew there (+inf:
    the background, None). None where no triangle is hit."""
    if not np.isfinite(depth):
        return None
    eye, direction = pixel_ray(scene, mesh, x, y)
    camera = scene_camera(scene, mesh.view_bounds, mesh.view_points)
    forward = np.subtract(camera.target, camera.position)
    forward = forward / np.linalg.norm(forward)
    t_depth = depth / float(direction @ forward)
    guess = eye + t_depth * direction
    starts = np.cumsum([0] + [s.triangle_count for s in mesh.surfaces])  # (none: points)
    corners = np.concatenate([np.zeros((0, 3, 3))] + [s.positions[s.indices]
                                                      for s in mesh.triangle_surfaces])
    lo, hi = mesh.view_bounds
    tol = PICK_TOLERANCE * float(np.linalg.norm(hi - lo)) + 1e-300
    near = np.flatnonzero(np.all((corners.min(axis=1) - tol <= guess)
                                 & (guess <= corners.max(axis=1) + tol), axis=1))
    plane = clip_plane(scene.aids, mesh.view_bounds)
    for candidates in (near, np.arange(len(corners))):  # all of them where none is near
        t, _ = ray_hits(eye, direction, corners[candidates])
        if plane is not None:
            points = eye + np.where(np.isfinite(t), t, 0.0)[:, None] * direction
            t = np.where(points @ plane[:3] + plane[3] >= 0, t, np.inf)
        near_depth = np.abs(t - t_depth) <= tol  # (the pixel may show a point or a line,
        t = np.where(near_depth, t, np.inf)      # with a triangle hidden behind it)
        if np.isfinite(t).any():
            k = int(np.argmin(np.where(np.isfinite(t), np.abs(t - t_depth), np.inf)))
            c = corners[candidates[k]]
            back = float(np.cross(c[1] - c[0], c[2] - c[0]) @ direction) > 0
            point = eye + t[k] * direction
            if plane is not None and back:  # seen through the cut: the point on the cap
                point = eye + float(-(plane[:3] @ eye + plane[3]) / (plane[:3] @ direction)
                                    ) * direction
            return _pick(mesh, (x, y), int(candidates[k]), point, starts,
                         plane is not None and back)
    return None


def nearest_corner(surface: Surface, local: int, point: np.ndarray) -> tuple[int, float]:
    """(index in the surface, distance) of triangle ``local``'s corner nearest ``point``:
    what a pick and a probe both report."""
    corners = surface.indices[local]
    gaps = np.linalg.norm(surface.positions[corners] - np.asarray(point), axis=1)
    nearest = int(np.argmin(gaps))
    return int(corners[nearest]), float(gaps[nearest])


def _pick(mesh: Mesh, pixel: tuple[int, int], triangle: int, point: np.ndarray,
          starts: np.ndarray, on_cap: bool) -> Pick:
    surface = int(np.searchsorted(starts, triangle, side="right") - 1)  # the one that has it
    s = mesh.surfaces[surface]
    vertex, gap = nearest_corner(s, int(triangle - starts[surface]), point)
    return Pick(pixel, _v(point), triangle, surface, vertex, _v(s.positions[vertex]), gap,
                on_cap)


def _v(a: np.ndarray) -> Vec:
    return (float(a[0]), float(a[1]), float(a[2]))
