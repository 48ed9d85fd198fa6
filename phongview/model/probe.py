"""The Phong model at one pixel, from the float64 reference: which surface point the pixel's
centre sees, the vectors there, and what each light and term adds.

    I = k_a i_a + sum_lights (k_d i_d max(N.L, 0) + k_s i_s max(R.V, 0)^alpha)

The pixel is covered, its triangle picked and its barycentric coordinates found exactly as
``render_reference`` does (homogeneous rasterisation at the pixel centre, the nearest depth),
and the colour is the reference's own (``_shade_surface``), so that a probe's encoded value
is the reference image's pixel. The per-light terms are evaluated at the fragment with the
shading's normal (``phong``, ``blinn``, ``flat``; ``gouraud`` interpolates colours made at
the vertices, so its per-light terms are the fragment's, not its total's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phongview.geometry.mesh import Mesh
from phongview.model.aids import clip_plane
from phongview.model.framing import scene_camera
from phongview.model.lobes import blinn_exponent
from phongview.model.pick import nearest_corner
from phongview.model.reference import (
    _clip_corners,
    _light_dirs,
    _shade_surface,
    _snapped,
    _stack,
    _unit,
    covers,
    encode,
    surface_albedo,
)
from phongview.model.texturing import texture_lod
from phongview.model.transforms import clip_from_world, with_world_lights
from phongview.model.variant import active_lights
from phongview.scene.data import Light, Material, Scene
from phongview.scene.terms import term_scene

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class LightAtPoint:
    """One light at the probed point: L (to the light), R (mirror of L; with Blinn's lobe
    ``lobe_vector`` is H), their dot products, the lobe's power, and the RGB it adds."""

    index: int  # in the scene's lights
    L: Vec
    lobe_vector: Vec  # R, or H for shading = "blinn"
    n_dot_l: float
    lobe_dot: float  # R.V (or N.H), clamped at 0
    power: float     # (R.V)^alpha (or (N.H)^alpha'), 0 where the gate is shut
    gated: bool      # the specular term applies: N.L > 0
    diffuse: Vec     # k_d i_d max(N.L, 0) (times the surface's own colour)
    specular: Vec    # k_s i_s power


@dataclass(frozen=True)
class Probe:
    """The model at pixel (x, y) (row 0 at the top), in world space."""

    pixel: tuple[int, int]
    point: Vec
    triangle: int     # in the mesh's surfaces taken in order
    surface: int
    barycentric: Vec  # perspective-correct, of the triangle's corners in order
    N: Vec
    V: Vec
    lights: tuple[LightAtPoint, ...]
    ambient: Vec      # k_a i_a (times the surface's own colour)
    total: Vec        # before the clamp, linear
    clamped: Vec
    encoded: tuple[int, int, int]  # the 8-bit value the image holds
    shininess: float  # the exponent the lobe used
    #: the GL image's pixel there, read back (``phongview.probe``; None from the reference)
    gl: tuple[int, int, int] | None = None
    vertex: int = -1  # the triangle's corner nearest the point, its index in its surface
    vertex_distance: float = 0.0

    def lines(self) -> list[str]:
        """The probe as a person reads it: a line a quantity, each light's indented."""
        def v(values: tuple[float, ...]) -> str:
            return "(" + ", ".join(f"{float(c):.6g}" for c in values) + ")"

        out = [f"pixel {self.pixel[0]},{self.pixel[1]}: point {v(self.point)}",
               f"triangle {self.triangle} (surface {self.surface}), barycentric "
               f"{v(self.barycentric)}, nearest vertex {self.vertex} "
               f"({self.vertex_distance:.6g} away)",
               f"N {v(self.N)}  V {v(self.V)}  exponent {self.shininess:.6g}",
               f"ambient k_a i_a {v(self.ambient)}"]
        for light in self.lights:
            gate = "" if light.gated else "  (N.L <= 0: no highlight)"
            out += [f"light {light.index}: L {v(light.L)}  R {v(light.lobe_vector)}",
                    f"  N.L {light.n_dot_l:.6g}  R.V {light.lobe_dot:.6g}  power "
                    f"{light.power:.6g}{gate}",
                    f"  diffuse {v(light.diffuse)}  specular {v(light.specular)}"]
        out += [f"total {v(self.total)}  clamped {v(self.clamped)}",
                f"8-bit {self.encoded}" + ("" if self.gl is None else f"  GL {self.gl}")]
        return out

    def record(self) -> dict[str, object]:
        """The probe as plain data (``phongview probe --json``)."""
        import dataclasses

        return dataclasses.asdict(self)


class NoSurface(ValueError):
    """The pixel's centre sees no surface."""


def _fragment(scene: Scene, mesh: Mesh, x: int, y: int
              ) -> tuple[int, np.ndarray, bool, np.ndarray, np.ndarray, tuple[int, int]]:
    """(triangle, barycentrics, front facing, clip corners, eye, (surface, triangle in it))
    at the pixel's centre, as the reference rasterises it."""
    width, height = scene.render.width, scene.render.height
    camera = scene_camera(scene, mesh.view_bounds, mesh.view_points)
    stacked = _stack(mesh)
    clip = _clip_corners(stacked, clip_from_world(camera, mesh.view_bounds, width, height))
    gy = height - 1 - y  # GL's rows from the bottom
    ndc = np.array([(x + 0.5) / width * 2.0 - 1.0, (gy + 0.5) / height * 2.0 - 1.0, 1.0])
    xyw = clip[..., [0, 1, 3]].transpose(0, 2, 1)
    det = np.linalg.det(xyw)
    usable = np.isfinite(det) & (np.abs(det) > 1e-300) & np.any(clip[..., 3] > 0, axis=1)
    tris = np.flatnonzero(usable)
    inverse = np.linalg.inv(xyw[tris])
    beta = np.einsum("tij,j->ti", inverse, ndc)
    total = beta.sum(axis=1)
    # Coverage on the snapped corners, as the reference rasterises (``_rasterise``).
    edges = np.linalg.inv(_snapped(clip[tris], width, height)[..., [0, 1, 3]].transpose(0, 2, 1))
    edge_beta = np.einsum("tij,j->ti", edges, ndc)
    covered = covers(edge_beta, edge_beta.sum(axis=1), edges)
    tris, beta, total = tris[covered], beta[covered], total[covered]
    alpha = beta / total[:, None]
    plane = clip_plane(scene.aids, mesh.view_bounds)
    if plane is not None:  # the section's cut-away side is no surface
        P = np.einsum("ki,kij->kj", alpha, stacked.corners[tris])
        kept = P @ plane[:3] + plane[3] >= 0.0
        tris, alpha = tris[kept], alpha[kept]
    depth = np.einsum("ki,ki->k", alpha, clip[tris, :, 2]) / np.einsum(
        "ki,ki->k", alpha, clip[tris, :, 3])
    keep = (depth >= -1.0) & (depth <= 1.0)
    if not keep.any():
        raise NoSurface(f"no surface at pixel {x},{y}")
    k = np.flatnonzero(keep)[np.argmin(depth[keep])]
    tri = int(tris[k])
    front = bool(det[tri] > 0)
    surface = int(stacked.surface[tri])
    return tri, alpha[k], front, clip, np.asarray(camera.position, float), (
        surface, int(stacked.local[tri]))


def probe_reference(scene: Scene, mesh: Mesh, x: int, y: int) -> Probe:
    """The reference's model at pixel (x, y); ``NoSurface`` where the pixel shows the
    background (``ValueError`` where it is outside the image)."""
    width, height = scene.render.width, scene.render.height
    if not (0 <= x < width and 0 <= y < height):
        raise ValueError(f"pixel {x},{y} is outside the {width}x{height} image")
    scene = term_scene(scene)
    camera = scene_camera(scene, mesh.view_bounds, mesh.view_points)
    scene = with_world_lights(scene, camera)
    tri, alpha, front, clip, eye, (index, local) = _fragment(scene, mesh, x, y)
    if not front and scene.aids.clip is not None:
        raise NoSurface(f"pixel {x},{y} shows the section's cap (the plane, matte in the cap "
                        "colour)")
    surface = mesh.surfaces[index]
    material = scene.material.over(surface.material)
    lod = None
    if surface.texture is not None and surface.uvs is not None:
        lod = texture_lod(clip[[tri]], surface.uvs[surface.indices[[local]]],
                          np.array([x]), np.array([height - 1 - y]), width, height,
                          surface.texture.image.shape[1::-1])
    total = _shade_surface(scene, surface, material, np.array([local]), alpha[None],
                           np.array([front]), eye, lod)[0]
    corners = surface.indices[local]
    P = alpha @ surface.positions[corners]
    N = _normal(scene, surface.positions[corners], surface.normals[corners], alpha, front)
    V = _unit((eye - P)[None])[0]
    albedo = surface_albedo(surface, alpha[None], corners[None], lod)[0]
    lights = tuple(_light_at(i, light, P, N, V, scene, material, albedo)
                   for i, light in enumerate(scene.lights)
                   if light in active_lights(scene.lights, material))
    ambient = np.asarray(material.ambient) * np.asarray(scene.ambient.color) * albedo
    clamped = np.clip(total, 0.0, 1.0)
    encoded = encode(clamped[None, None], scene.render.color_space)[0, 0]
    vertex, gap = nearest_corner(surface, local, P)  # as a pick reports it
    return Probe((x, y), _v(P), tri, index, _v(alpha), _v(N), _v(V), lights, _v(ambient),
                 _v(total), _v(clamped), (int(encoded[0]), int(encoded[1]), int(encoded[2])),
                 _exponent(scene, material.shininess or 0.0), vertex=vertex,
                 vertex_distance=gap)


def _v(a: np.ndarray) -> Vec:
    return (float(a[0]), float(a[1]), float(a[2]))


def _exponent(scene: Scene, shininess: float) -> float:
    return blinn_exponent(shininess) if scene.render.shading == "blinn" else shininess


def _normal(scene: Scene, corners: np.ndarray, normals: np.ndarray, alpha: np.ndarray,
            front: bool) -> np.ndarray:
    """The shading's N at the fragment, as ``_shade_surface`` takes it."""
    if scene.render.shading == "flat":
        N = np.asarray(_unit(np.cross(corners[1] - corners[0], corners[2] - corners[0])[None])[0])
    else:
        N = np.asarray(_unit((alpha @ normals)[None])[0])
    return -N if (not front and scene.render.two_sided) else N


def _light_at(index: int, light: Light, P: np.ndarray, N: np.ndarray, V: np.ndarray,
              scene: Scene, material: Material, albedo: np.ndarray) -> LightAtPoint:
    L_all, valid = _light_dirs(light, P[None])
    L = np.asarray(L_all[0])
    n_dot_l = float(N @ L)
    gated = bool(valid[0]) and n_dot_l > 0
    blinn = scene.render.shading == "blinn"
    lobe_vector = _unit((L + V)[None])[0] if blinn else 2.0 * n_dot_l * N - L
    lobe_dot = max(float((N if blinn else V) @ lobe_vector), 0.0)
    exponent = _exponent(scene, material.shininess or 0.0)
    power = (1.0 if exponent == 0 else lobe_dot ** exponent) if gated else 0.0
    kd, ks = np.asarray(material.diffuse), np.asarray(material.specular)
    diffuse = kd * np.asarray(light.diffuse) * (n_dot_l if gated else 0.0) * albedo
    specular = ks * np.asarray(light.specular) * power
    return LightAtPoint(index, _v(L), _v(lobe_vector), n_dot_l, lobe_dot, power, gated,
                        _v(diffuse), _v(specular))
