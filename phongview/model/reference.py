"""The float64 numpy reference renderer: the definition of phongview's image.

Same triangles, same camera, same model as the GL renderer, shaped like the GPU pipeline:
project (clip_from_world) -> rasterise at pixel centres -> interpolate perspective-correctly
-> shade -> clamp -> encode -> round to 8 bits. Shading, per pixel:

    I = k_a i_a + sum_lights k_d i_d max(N.L, 0) + k_s i_s max(R.V, 0)^alpha

(``shading = "blinn"``: max(N.H, 0)^alpha' for the lobe, H = normalize(L + V), alpha' the
exponent of the same highlight width, ``model.lobes``.)

N (the interpolated normal, renormalised; flipped on back faces when two_sided), L (to the
light: -normalize(direction), or normalize(position - P)), V = normalize(eye - P), and
R = 2 (N.L) N - L are unit vectors pointing away from the surface. The specular term is zero
where N.L <= 0, and 0^0 = 1. A point light exactly at P adds nothing. The surface's own colour
(albedo: the texture, sampled as ``model.texturing`` defines, times vertex colours)
multiplies k_d and k_a alike: I = (k_a i_a + sum k_d i_d max(N.L, 0)) albedo + specular.
Lights given in camera space are turned into world lights for the frame's camera first.

Rasterisation is homogeneous (Olano & Greer 1997): barycentrics come from the inverse of each
triangle's clip-space (x, y, w) matrix, so no clipping is needed and the camera may sit inside
the mesh. Pixels are covered inclusively at edges; compare away from silhouettes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phongview.geometry.edges import feature_edges
from phongview.geometry.mesh import Mesh, Surface
from phongview.model.aids import clip_plane, edge_coverage, edge_distance
from phongview.model.color import linear_to_srgb
from phongview.model.framing import scene_camera
from phongview.model.lobes import blinn_exponent
from phongview.model.sampling import jitter_matrix, sample_offsets
from phongview.model.texturing import sample_texture, texture_lod
from phongview.model.transforms import clip_from_world, with_world_lights
from phongview.model.variant import active_lights, alpha_mode
from phongview.scene.data import (
    DEFAULT_CREASE_ANGLE,
    DEFAULT_MATERIAL,
    Camera,
    DirectionalLight,
    Light,
    Material,
    Scene,
)
from phongview.scene.terms import term_scene

#: A sample within this fraction of the barycentric sum of an edge is on it (rounding had
#: left some exactly on a shared edge to neither triangle: a crack the GL never has), and
#: the fill rule gives it to one of the two.
EDGE_TOLERANCE = 1e-12


def covers(beta: np.ndarray, total: np.ndarray, inverse: np.ndarray) -> np.ndarray:
    """Whether the samples with homogeneous barycentrics ``beta`` (..., 3) (sum ``total``)
    are covered, ``inverse`` (..., 3, 3) the triangles' (x, y, w) inverses (row i: beta_i's
    coefficients). Inside, or on an edge that owns its samples: the GL's fill rule in window
    space with y up (measured on llvmpipe), left and bottom edges: those whose barycentric
    rises to the right, or, level, upwards."""
    band = EDGE_TOLERANCE * total[..., None]
    gx, gy = inverse[..., 0], inverse[..., 1]
    level = np.abs(gx) <= 1e-9 * np.abs(gy)
    owns = np.where(level, gy > 0, gx > 0)
    return np.asarray((total > 0) & np.all((beta > band) | ((beta >= -band) & owns), axis=-1))
#: Candidate pixels evaluated per numpy batch (memory ~ 200 bytes each).
BATCH_PIXELS = 1 << 21


@dataclass(frozen=True)
class ReferenceImage:
    rgba: np.ndarray      # (H, W, 4) uint8, row 0 at the top
    linear: np.ndarray    # (H, W, 3) float64, before the clamp
    covered: np.ndarray   # (H, W) bool: a triangle covers the pixel centre
    triangle: np.ndarray  # (H, W) int64: global triangle id, -1 for background


@dataclass(frozen=True)
class _Fragments:
    pixel: np.ndarray   # (K,) flat index, GL row order (row 0 at the bottom)
    depth: np.ndarray   # (K,) NDC z
    tri: np.ndarray     # (K,) triangle index within the stacked geometry
    alpha: np.ndarray   # (K, 3) perspective-correct barycentrics


def _bbox_sizes(clip: np.ndarray, width: int, height: int) -> tuple[np.ndarray, ...]:
    """Per triangle (T, 3, 4) clip coords: pixel bbox (x0, y0, x1, y1); whole screen if w <= 0."""
    w = clip[..., 3]
    safe = np.all(w > 0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        px = (clip[..., 0] / w + 1.0) * 0.5 * width - 0.5
        py = (clip[..., 1] / w + 1.0) * 0.5 * height - 0.5
    x0 = np.where(safe, np.floor(np.nanmin(px, axis=1)), 0)
    x1 = np.where(safe, np.ceil(np.nanmax(px, axis=1)), width - 1)
    y0 = np.where(safe, np.floor(np.nanmin(py, axis=1)), 0)
    y1 = np.where(safe, np.ceil(np.nanmax(py, axis=1)), height - 1)
    x0, y0 = np.clip(x0, 0, width - 1), np.clip(y0, 0, height - 1)
    x1, y1 = np.clip(x1, -1, width - 1), np.clip(y1, -1, height - 1)
    return x0.astype(np.int64), y0.astype(np.int64), x1.astype(np.int64), y1.astype(np.int64)


def _inverses(clip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(each triangle's (x, y, w) inverse (T, 3, 3), whether it has one (T,))."""
    xyw = clip[..., [0, 1, 3]].transpose(0, 2, 1)  # (T, 3 rows x/y/w, 3 vertices)
    det = np.linalg.det(xyw)
    usable = np.isfinite(det) & (np.abs(det) > 1e-300)
    inverse = np.zeros_like(xyw)
    inverse[usable] = np.linalg.inv(xyw[usable])
    return inverse, usable


def _rasterise(clip: np.ndarray, width: int, height: int) -> _Fragments:
    """Every (pixel, triangle) pair whose pixel centre the triangle covers, with depth.
    Coverage is decided on the corners snapped to the sub-pixel grid (``SUBPIXEL_STEPS``),
    as the GL's rasteriser does; the barycentrics and depth come from the corners as they
    are, as the GL interpolates."""
    inverse, usable = _inverses(clip)
    snapped_inverse, snapped_usable = _inverses(_snapped(clip, width, height))
    usable &= snapped_usable
    x0, y0, x1, y1 = _bbox_sizes(clip, width, height)
    bw, bh = x1 - x0 + 1, y1 - y0 + 1
    usable &= (bw > 0) & (bh > 0) & np.any(clip[..., 3] > 0, axis=1)  # not wholly behind
    side = np.maximum(bw, bh)
    bucket = np.where(usable, np.ceil(np.log2(np.maximum(side, 1))).astype(np.int64), -1)
    parts = []
    for b in np.unique(bucket[bucket >= 0]):
        tris = np.flatnonzero(bucket == b)
        s = 1 << int(b)
        step = max(1, BATCH_PIXELS // (s * s))
        for start in range(0, len(tris), step):
            chunk = tris[start:start + step]
            parts.append(_cover(chunk, s, x0, y0, x1, y1, (inverse, snapped_inverse), clip,
                                width, height))
    if not parts:
        empty = np.zeros(0, dtype=np.int64)
        return _Fragments(empty, np.zeros(0), empty, np.zeros((0, 3)))
    return _Fragments(*(np.concatenate(p) for p in zip(*parts, strict=True)))


def _cover(chunk: np.ndarray, s: int, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray,
           y1: np.ndarray, inverses: tuple[np.ndarray, np.ndarray], clip: np.ndarray,
           width: int, height: int) -> tuple[np.ndarray, ...]:
    grid = np.arange(s)
    gx = x0[chunk, None, None] + grid[None, None, :]
    gy = y0[chunk, None, None] + grid[None, :, None]
    inside_box = (gx <= x1[chunk, None, None]) & (gy <= y1[chunk, None, None])
    gx, gy = np.broadcast_arrays(gx, gy)
    ndc_x = (gx + 0.5) / width * 2.0 - 1.0
    ndc_y = (gy + 0.5) / height * 2.0 - 1.0
    def barycentrics(m: np.ndarray) -> np.ndarray:  # m (C, 3, 3) -> (C, s, s, 3)
        return np.asarray(m[:, None, None, :, 0] * ndc_x[..., None]
                          + m[:, None, None, :, 1] * ndc_y[..., None] + m[:, None, None, :, 2])

    m = inverses[1][chunk]  # (C, 3, 3), of the snapped corners: coverage
    edge = barycentrics(m)
    covered = inside_box & covers(edge, edge.sum(axis=-1), m[:, None, None])
    beta = barycentrics(inverses[0][chunk])  # of the corners as they are: interpolation
    total = beta.sum(axis=-1)
    c, iy, ix = np.nonzero(covered)
    alpha = beta[c, iy, ix] / total[c, iy, ix, None]
    tri = chunk[c]
    z = np.einsum("ki,ki->k", alpha, clip[tri, :, 2])
    w = np.einsum("ki,ki->k", alpha, clip[tri, :, 3])
    depth = z / w
    keep = (depth >= -1.0) & (depth <= 1.0)
    pixel = gy[c, iy, ix] * width + gx[c, iy, ix]
    return pixel[keep], depth[keep], tri[keep], alpha[keep]


def _kept(frags: _Fragments, stacked: _Stacked, plane: np.ndarray | None) -> _Fragments:
    """The fragments on the kept side of the section plane (all of them without one)."""
    if plane is None:
        return frags
    P = np.einsum("ki,kij->kj", frags.alpha, stacked.corners[frags.tri])
    keep = P @ plane[:3] + plane[3] >= 0.0
    return _Fragments(frags.pixel[keep], frags.depth[keep], frags.tri[keep], frags.alpha[keep])


def drawn_edges(scene: Scene, mesh: Mesh) -> np.ndarray:
    """(T, 3) bool over the stacked triangles: which edges ``aids.edges`` draws (edge k from
    corner k to corner k + 1)."""
    crease = DEFAULT_CREASE_ANGLE
    if scene.mesh is not None and scene.mesh.crease_angle is not None:
        crease = scene.mesh.crease_angle
    parts = [feature_edges(s.positions, s.indices, crease) if scene.aids.edges == "feature"
             else np.full((len(s.indices), 3), scene.aids.edges == "all")
             for s in mesh.triangle_surfaces]
    return np.concatenate(parts) if parts else np.zeros((0, 3), dtype=bool)


def _caps(scene: Scene, mesh: Mesh, linear: np.ndarray, frags: _Fragments, front: np.ndarray,
          eye: np.ndarray) -> None:
    """Where a back face shows through the cut: the cap, the plane where the pixel's ray
    meets it, N = -n (facing the cut-away side), k_a = k_d = the cap colour, k_s = 0, lit by
    the lights of the surface behind it."""
    plane = clip_plane(scene.aids, mesh.view_bounds)
    assert plane is not None
    stacked = _stack(mesh)
    back = ~front
    P_back = np.einsum("ki,kij->kj", frags.alpha[back], stacked.corners[frags.tri[back]])
    ray = P_back - eye
    t = -(plane[:3] @ eye + plane[3]) / (ray @ plane[:3])
    P = eye + t[:, None] * ray
    N = np.broadcast_to(-plane[:3], P.shape)
    cap = np.clip(np.asarray(scene.aids.cap_color, dtype=np.float64), 0.0, 1.0)
    colour = np.empty_like(P)
    surface_of = stacked.surface[frags.tri[back]]
    for i in np.unique(surface_of):
        on = surface_of == i
        material = scene.material.over(mesh.surfaces[i].material)
        lights = active_lights(scene.lights, material)
        diffuse, _ = light_sums(P[on], N[on], _unit(eye - P[on]), lights,
                                material.shininess or 0.0)
        colour[on] = np.clip(cap * (np.asarray(scene.ambient.color) + diffuse), 0.0, 1.0)
    linear[frags.pixel[back]] = colour


def _with_aids(scene: Scene, mesh: Mesh, linear: np.ndarray, frags: _Fragments,
               clip: np.ndarray, front: np.ndarray, cut: bool, eye: np.ndarray) -> None:
    """The cap (``_caps``, where a section cuts) and the edges' coverage mixed in after the
    clamp (``model.aids``), into ``linear`` (W H, 3) in place."""
    if cut:
        _caps(scene, mesh, linear, frags, front, eye)
    if scene.aids.edges == "off":
        return
    colour = linear[frags.pixel]
    _edge_mix(scene, mesh, colour, frags, clip, front, cut)
    linear[frags.pixel] = colour


def _edge_mix(scene: Scene, mesh: Mesh, colour: np.ndarray, frags: _Fragments,
              clip: np.ndarray, front: np.ndarray, cut: bool) -> None:
    """The edges' coverage mixed into the fragments' ``colour`` (K, 3) in place, after the
    clamp (not on a section's cap)."""
    width, height = scene.render.width, scene.render.height
    drawn = drawn_edges(scene, mesh)[frags.tri]
    px = (frags.pixel % width).astype(np.float64) + 0.5
    py = (frags.pixel // width).astype(np.float64) + 0.5
    coverage = edge_coverage(edge_distance(clip[frags.tri], drawn, px, py, width, height),
                             scene.aids.edge_width)
    if cut:
        coverage[~front] = 0.0
    on = coverage > 0
    a = coverage[on, None]
    edge = np.clip(np.asarray(scene.aids.edge_color, dtype=np.float64), 0.0, 1.0)
    colour[on] = np.clip(colour[on], 0.0, 1.0) * (1.0 - a) + edge * a


def _nearest(frags: _Fragments) -> _Fragments:
    """The fragment with the least depth at each pixel (the depth test, LESS)."""
    if len(frags.pixel) == 0:
        return frags
    order = np.lexsort((frags.depth, frags.pixel))
    pixel = frags.pixel[order]
    first = np.r_[True, pixel[1:] != pixel[:-1]]
    pick = order[first]
    return _Fragments(frags.pixel[pick], frags.depth[pick], frags.tri[pick], frags.alpha[pick])


def _light_dirs(light: Light, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(L (K, 3) unit, valid (K,) bool) for each shaded point P."""
    if isinstance(light, DirectionalLight):
        d = np.asarray(light.direction, dtype=np.float64)
        return np.broadcast_to(-d / np.linalg.norm(d), P.shape), np.ones(len(P), dtype=bool)
    to_light = np.asarray(light.position, dtype=np.float64) - P
    length = np.linalg.norm(to_light, axis=1)
    valid = length > 0
    return to_light / np.where(valid, length, 1.0)[:, None], valid


def light_sums(P: np.ndarray, N: np.ndarray, V: np.ndarray, lights: tuple[Light, ...],
               shininess: float, blinn: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(sum i_d max(N.L,0), sum i_s max(R.V,0)^alpha [N.L > 0]), each (K, 3) float64. With
    ``blinn``, the lobe is Blinn's max(N.H, 0)^alpha' instead, H = normalize(L + V) (zero
    where L + V is) and alpha' = ``lobes.blinn_exponent(alpha)``: the same highlight width."""
    diffuse = np.zeros_like(P)
    specular = np.zeros_like(P)
    exponent = blinn_exponent(shininess) if blinn else shininess
    for light in lights:
        L, valid = _light_dirs(light, P)
        n_dot_l = np.einsum("ij,ij->i", N, L)
        lit = valid & (n_dot_l > 0)
        if blinn:
            lobe = np.maximum(np.einsum("ij,ij->i", N, _unit(L + V)), 0.0)
        else:
            R = 2.0 * n_dot_l[:, None] * N - L
            lobe = np.maximum(np.einsum("ij,ij->i", R, V), 0.0)
        power = np.ones_like(lobe) if exponent == 0 else lobe ** exponent
        diffuse += np.where(lit, n_dot_l, 0.0)[:, None] * np.asarray(light.diffuse)
        specular += np.where(lit, power, 0.0)[:, None] * np.asarray(light.specular)
    return diffuse, specular


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


@dataclass(frozen=True)
class _Stacked:
    """Every surface's triangles in one array set, with per-triangle surface ids."""

    corners: np.ndarray  # (T, 3, 3) world positions
    normals: np.ndarray  # (T, 3, 3)
    surface: np.ndarray  # (T,) index into mesh.surfaces
    local: np.ndarray    # (T,) triangle index within its surface


def _stack(mesh: Mesh) -> _Stacked:
    """The triangle surfaces' triangles (a point cloud's or line set's are not defined here:
    the GL's round points and lines have no reference yet)."""
    corners, normals, surface, local = [np.zeros((0, 3, 3))], [np.zeros((0, 3, 3))], [
        np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    for i, s in enumerate(mesh.surfaces):
        if s.kind != "triangles":
            continue
        corners.append(s.positions[s.indices])
        normals.append(s.normals[s.indices])
        surface.append(np.full(len(s.indices), i))
        local.append(np.arange(len(s.indices)))
    return _Stacked(*(np.concatenate(a) for a in (corners, normals, surface, local)))


def _shade_surface(scene: Scene, surface: Surface, material: Material, tri: np.ndarray,
                   alpha: np.ndarray, front: np.ndarray, eye: np.ndarray,
                   lod: np.ndarray | None = None) -> np.ndarray:
    """Linear colour (K, 3) of the fragments ``tri``/``alpha`` on one surface (``lod``: the
    texture's level of detail per fragment)."""
    corner_ids = surface.indices[tri]  # (K, 3)
    P = np.einsum("ki,kij->kj", alpha, surface.positions[corner_ids])
    V = _unit(eye - P)
    lights = active_lights(scene.lights, material)
    two_sided = scene.render.two_sided
    shading = scene.render.shading
    if shading == "flat":
        c = surface.positions[corner_ids]
        N = _unit(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]))
    else:
        N = _unit(np.einsum("ki,kij->kj", alpha, surface.normals[corner_ids]))
    flip = (~front & two_sided)[:, None]
    if shading == "gouraud":
        diffuse, specular = _gouraud(surface, corner_ids, alpha, flip, eye, lights, material)
    else:
        N = np.where(flip, -N, N)
        diffuse, specular = light_sums(P, N, V, lights, material.shininess or 0.0,
                                       blinn=shading == "blinn")
    return combine(scene, material, diffuse, specular,
                   surface_albedo(surface, alpha, corner_ids, lod))


def surface_albedo(surface: Surface, alpha: np.ndarray, corner_ids: np.ndarray,
                   lod: np.ndarray | None) -> np.ndarray:
    """(K, 3): the surface's own colour at K fragments (barycentrics ``alpha`` of the
    triangles' ``corner_ids``): the texture times the vertex colours, which modulate k_d and
    k_a."""
    albedo = np.ones((len(alpha), 3))
    if surface.texture is not None and surface.uvs is not None:
        albedo *= sample_texture(surface.texture.image,
                                 np.einsum("ki,kij->kj", alpha, surface.uvs[corner_ids]),
                                 surface.texture.wrap_uv, lod)
    if surface.colors is not None:
        albedo *= np.einsum("ki,kij->kj", alpha, surface.colors[corner_ids])
    return albedo


def combine(scene: Scene, material: Material, diffuse: np.ndarray, specular: np.ndarray,
            albedo: np.ndarray | float = 1.0) -> np.ndarray:
    """(k_a i_a + k_d sum of i_d max(N.L, 0)) albedo + k_s (sum of the specular terms):
    (K, 3). ``albedo`` (K, 3) is the surface's own colour, a diffuse texture times vertex
    colours: it modulates k_a as well as k_d (phongview reads no ambient textures)."""
    ambient = np.asarray(material.ambient) * np.asarray(scene.ambient.color)
    kd = np.asarray(material.diffuse)
    return np.asarray((ambient + kd * diffuse) * albedo + np.asarray(material.specular) * specular)


def _gouraud(surface: Surface, corner_ids: np.ndarray, alpha: np.ndarray, flip: np.ndarray,
             eye: np.ndarray, lights: tuple[Light, ...],
             material: Material) -> tuple[np.ndarray, np.ndarray]:
    """Per-vertex light sums, interpolated: the Gouraud mode."""
    P = surface.positions[corner_ids].reshape(-1, 3)
    N = _unit(surface.normals[corner_ids].reshape(-1, 3))
    N = np.where(np.repeat(flip, 3, axis=0), -N, N)
    d, s = light_sums(P, N, _unit(eye - P), lights, material.shininess or 0.0)
    d, s = d.reshape(-1, 3, 3), s.reshape(-1, 3, 3)
    return np.einsum("ki,kij->kj", alpha, d), np.einsum("ki,kij->kj", alpha, s)


def encode(linear: np.ndarray, color_space: str) -> np.ndarray:
    """Clamp to [0, 1], encode per ``color_space``, round to 8 bits."""
    c = np.clip(linear, 0.0, 1.0)
    if color_space == "srgb":
        c = linear_to_srgb(c)
    return np.asarray(np.round(c * 255.0).astype(np.uint8))


def fragment_alpha(surface: Surface, material: Material, corner_ids: np.ndarray,
                   bary: np.ndarray, lod: np.ndarray | None) -> np.ndarray:
    """(K,) the alpha of K fragments: the opacity, times the texture's alpha (where the
    surface's file says it counts) and the interpolated vertex colours' alpha."""
    a = np.full(len(bary), material.opacity if material.opacity is not None else 1.0)
    if surface.texture_alpha and surface.texture is not None and surface.uvs is not None:
        uv = np.einsum("ki,kij->kj", bary, surface.uvs[corner_ids])
        a *= sample_texture(surface.texture.image, uv, surface.texture.wrap_uv, lod,
                            alpha=True)[:, 3]
    if surface.alphas is not None:
        a *= np.einsum("ki,ki->k", bary, surface.alphas[corner_ids])
    return a


def _select(frags: _Fragments, keep: np.ndarray) -> _Fragments:
    return _Fragments(frags.pixel[keep], frags.depth[keep], frags.tri[keep], frags.alpha[keep])


class _Frame:
    """What shading a set of fragments needs: the scene (world lights), mesh, clip corners,
    eye and the stacked triangles."""

    def __init__(self, scene: Scene, mesh: Mesh, stacked: _Stacked, clip: np.ndarray,
                 eye: np.ndarray) -> None:
        self.scene, self.mesh, self.stacked, self.clip, self.eye = scene, mesh, stacked, clip, eye
        self.width, self.height = scene.render.width, scene.render.height
        self.modes = [alpha_mode(s, scene.material.over(s.material)) for s in mesh.surfaces]

    def lod(self, surface: Surface, frags: _Fragments, local: np.ndarray) -> np.ndarray | None:
        if surface.texture is None or surface.uvs is None:
            return None
        return texture_lod(self.clip[frags.tri], surface.uvs[surface.indices[local]],
                           frags.pixel % self.width, frags.pixel // self.width, self.width,
                           self.height, surface.texture.image.shape[1::-1])

    def alphas(self, frags: _Fragments) -> np.ndarray:
        """(K,) each fragment's alpha (1 on opaque surfaces)."""
        out = np.ones(len(frags.pixel))
        surface_of = self.stacked.surface[frags.tri]
        for i in np.unique(surface_of):
            if self.modes[i] == "opaque":
                continue
            on = surface_of == i
            sub = _select(frags, on)
            surface = self.mesh.surfaces[i]
            local = self.stacked.local[sub.tri]
            out[on] = fragment_alpha(surface, self.scene.material.over(surface.material),
                                     surface.indices[local], sub.alpha,
                                     self.lod(surface, sub, local))
        return out

    def shade(self, frags: _Fragments) -> tuple[np.ndarray, np.ndarray]:
        """((K, 3) linear colours, (K,) front facing) of fragments of any surfaces."""
        xyw = self.clip[frags.tri][..., [0, 1, 3]]
        front = np.linalg.det(xyw.transpose(0, 2, 1)) > 0  # counter-clockwise on screen
        colour = np.zeros((len(frags.pixel), 3))
        surface_of = self.stacked.surface[frags.tri]
        for i in np.unique(surface_of):
            on = surface_of == i
            sub = _select(frags, on)
            surface = self.mesh.surfaces[i]
            local = self.stacked.local[sub.tri]
            colour[on] = _shade_surface(self.scene, surface,
                                        self.scene.material.over(surface.material), local,
                                        sub.alpha, front[on], self.eye,
                                        self.lod(surface, sub, local))
        return colour, front


def render_reference_samples(scene: Scene, mesh: Mesh, samples: int | None = None
                             ) -> tuple[np.ndarray, np.ndarray]:
    """The anti-aliased image as ``model.sampling`` defines it: ``samples`` (default
    ``render.samples``) passes at the pattern's offsets, each clamped, averaged in linear
    light. (rgba (H, W, 4) uint8, coverage (H, W) float64: the share of samples that hit
    a surface)."""
    count = scene.render.samples if samples is None else samples
    total: np.ndarray | None = None
    coverage = np.zeros((scene.render.height, scene.render.width))
    premultiplied = scene.render.transparent
    alpha = np.zeros_like(coverage)
    for offset in sample_offsets(count):
        image = render_reference(scene, mesh, jitter=(float(offset[0]), float(offset[1])))
        a = image.rgba[..., 3] / 255.0 if premultiplied else np.ones_like(coverage)
        linear = np.clip(image.linear, 0.0, 1.0) * a[..., None]
        total = linear if total is None else total + linear
        coverage += image.covered
        alpha += a
    assert total is not None
    mean_alpha = alpha / count
    rgb = total / count
    if premultiplied:
        rgb = rgb / np.where(mean_alpha > 0, mean_alpha, 1.0)[..., None]
    out = encode(rgb, scene.render.color_space)
    a8 = np.round(mean_alpha * 255.0).astype(np.uint8) if premultiplied else np.full(
        coverage.shape, 255, np.uint8)
    return np.concatenate([out, a8[..., None]], axis=2), coverage / count


def render_reference(scene: Scene, mesh: Mesh,
                     jitter: tuple[float, float] = (0.5, 0.5)) -> ReferenceImage:
    """Render ``scene`` with ``mesh`` in float64. Slow but exact; MSAA is not modelled.
    ``render.show`` other than ``total`` renders that term alone (``scene.terms``). Each
    pixel is sampled at ``jitter`` within it (its centre; ``render_reference_samples``
    averages many).

    Transparency: a cut-out (mask) surface's fragments below its cutoff are not there; the
    nearest fragment of the other opaque surfaces is the opaque layer (or the background);
    every blended fragment in front of it is gathered, sorted by depth and composited front
    to back in linear light (premultiplied "over", each layer clamped as it is shaded), the
    opaque layer last. With a transparent background the coverage is the alpha."""
    scene = term_scene(scene)
    width, height = scene.render.width, scene.render.height
    bounds = mesh.view_bounds
    camera = scene_camera(scene, bounds, mesh.view_points)
    scene = with_world_lights(scene, camera)
    stacked = _stack(mesh)
    clip_from = jitter_matrix(jitter, width, height) @ clip_from_world(camera, bounds, width,
                                                                       height)
    clip = _clip_corners(stacked, clip_from)  # (T, 3, 4)
    plane = clip_plane(scene.aids, bounds)
    eye = np.asarray(camera.position, dtype=np.float64)
    frame = _Frame(scene, mesh, stacked, clip, eye)
    every = _kept(_rasterise(clip, width, height), stacked, plane)
    every = _without_cut_outs(frame, every)
    modes = np.array([*frame.modes, "opaque"])  # (the last: no surface, for empty arrays)
    blended = modes[stacked.surface[every.tri]] == "blend"
    frags = _nearest(_select(every, ~blended))
    linear = np.empty((width * height, 3))
    linear[:] = np.asarray(scene.render.background)
    colour, front = frame.shade(frags)
    linear[frags.pixel] = colour
    _with_aids(scene, mesh, linear, frags, clip, front, plane is not None, eye)
    covered = np.zeros(width * height, dtype=bool)
    covered[frags.pixel] = True
    coverage = covered.astype(np.float64)
    if blended.any():
        layers = _select(every, blended)
        linear, coverage = _composite(frame, layers, frags, linear, coverage)
        covered[layers.pixel] = True  # (in front of the opaque layer or not: it is there)
    triangle = np.full(width * height, -1, dtype=np.int64)
    triangle[frags.pixel] = frags.tri
    linear = linear.reshape(height, width, 3)[::-1]
    coverage = coverage.reshape(height, width)[::-1]
    alpha = np.full((height, width, 1), 255, np.uint8)
    if scene.render.transparent:  # coverage in alpha, the covered colour unblended (straight)
        alpha[..., 0] = np.round(np.clip(coverage, 0.0, 1.0) * 255.0).astype(np.uint8)
    rgb = encode(linear, scene.render.color_space)
    if scene.render.transparent:
        rgb[coverage <= 0] = 0
    rgba = np.concatenate([rgb, alpha], axis=2)
    return ReferenceImage(np.ascontiguousarray(rgba), np.ascontiguousarray(linear),
                          covered.reshape(height, width)[::-1].copy(),
                          triangle.reshape(height, width)[::-1].copy())


def _once(frags: _Fragments, stacked: _Stacked) -> _Fragments:
    """Each surface once at a pixel and depth: a pixel centre on the edge two of a surface's
    triangles share is covered by both here (inclusively), where the GL's tie-breaking rule
    gives it to one; as layers, both would count."""
    if len(frags.pixel) == 0:
        return frags
    surface = stacked.surface[frags.tri]
    order = np.lexsort((frags.depth, surface, frags.pixel))
    p, s, d = frags.pixel[order], surface[order], frags.depth[order]
    again = np.r_[False, (p[1:] == p[:-1]) & (s[1:] == s[:-1])
                  & (np.abs(d[1:] - d[:-1]) <= 1e-9)]  # the same point, up to rounding
    return _select(frags, np.sort(order[~again]))


def _without_cut_outs(frame: _Frame, frags: _Fragments) -> _Fragments:
    """``frags`` but a cut-out's (mask) fragments below its cutoff: no surface there."""
    modes = np.array([*frame.modes, "opaque"])[frame.stacked.surface[frags.tri]]
    if not (modes == "mask").any():
        return frags
    cutoff = np.array([frame.scene.material.over(s.material).alpha_cutoff or 0.0
                       for s in frame.mesh.surfaces])[frame.stacked.surface[frags.tri]]
    return _select(frags, (modes != "mask") | (frame.alphas(frags) >= cutoff))


def _composite(frame: _Frame, layers: _Fragments, opaque: _Fragments, linear: np.ndarray,
               coverage: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The blended ``layers`` in front of the ``opaque`` layer, composited front to back over
    ``linear`` (the opaque layer's colours or the background, (W H, 3)): (the result, its
    coverage (W H,)). With a transparent background the result is the straight colour of
    what covers the pixel."""
    depth = np.full(len(linear), np.inf)
    depth[opaque.pixel] = opaque.depth
    layers = _once(_select(layers, layers.depth < depth[layers.pixel]), frame.stacked)
    colour, front = frame.shade(layers)
    colour = np.clip(colour, 0.0, 1.0)
    a = frame.alphas(layers)
    if frame.scene.aids.edges != "off":  # the edges of a blended surface, as on any other
        _edge_mix(frame.scene, frame.mesh, colour, layers, frame.clip, front,
                  frame.scene.aids.clip is not None)
    order = np.lexsort((layers.depth, layers.pixel))
    pixel, colour, a = layers.pixel[order], colour[order], a[order]
    first = np.r_[True, pixel[1:] != pixel[:-1]]
    start = np.maximum.accumulate(np.where(first, np.arange(len(pixel)), 0))
    rank = np.arange(len(pixel)) - start
    transmit = np.ones(len(linear))
    premultiplied = np.zeros_like(linear)
    for r in range(int(rank.max()) + 1 if len(rank) else 0):
        at = rank == r  # at most one fragment a pixel at each rank
        p = pixel[at]
        premultiplied[p] += transmit[p, None] * a[at, None] * colour[at]
        transmit[p] *= 1.0 - a[at]
    base = np.clip(linear, 0.0, 1.0)
    if frame.scene.render.transparent:
        cover = 1.0 - transmit * (1.0 - coverage)
        total = premultiplied + (transmit * coverage)[:, None] * base
        return total / np.where(cover > 0, cover, 1.0)[:, None], cover
    return premultiplied + transmit[:, None] * base, np.ones(len(linear))


def render_reference_aovs(scene: Scene, mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """The dataset outputs, defined: (depth (H, W), normal (H, W, 3)) float64, row 0 at the
    top. depth: the camera-space distance along the view axis of the nearest surface at each
    pixel centre, in the mesh's units, +inf where none; normal: the world-space unit normal
    the shading uses there (interpolated, renormalised; with flat shading the triangle's
    plane normal; flipped on back faces when two-sided), zero where none. The mask is
    depth < inf."""
    width, height = scene.render.width, scene.render.height
    camera = scene_camera(scene, mesh.view_bounds, mesh.view_points)
    stacked = _stack(mesh)
    clip = _clip_corners(stacked, clip_from_world(camera, mesh.view_bounds, width, height))
    plane = clip_plane(scene.aids, mesh.view_bounds)
    frame = _Frame(scene, mesh, stacked, clip, np.asarray(camera.position, dtype=np.float64))
    every = _kept(_rasterise(clip, width, height), stacked, plane)
    frags = _nearest(_without_cut_outs(frame, every))
    xyw = clip[frags.tri][..., [0, 1, 3]]
    front = np.linalg.det(xyw.transpose(0, 2, 1)) > 0
    P = np.einsum("ki,kij->kj", frags.alpha, stacked.corners[frags.tri])
    if scene.render.shading == "flat":  # the triangle's plane normal, as flat shading's
        c = stacked.corners[frags.tri]
        N = _unit(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]))
    else:
        N = _unit(np.einsum("ki,kij->kj", frags.alpha, stacked.normals[frags.tri]))
    N = np.where((~front & scene.render.two_sided)[:, None], -N, N)
    forward = _unit(np.asarray(camera.target) - np.asarray(camera.position))
    depth = np.full(width * height, np.inf)
    depth[frags.pixel] = (P - np.asarray(camera.position)) @ forward
    normal = np.zeros((width * height, 3))
    normal[frags.pixel] = N
    return (depth.reshape(height, width)[::-1].copy(),
            normal.reshape(height, width, 3)[::-1].copy())


#: The rasteriser's sub-pixel precision: coverage is decided on window positions snapped to
#: 1/256 of a pixel (8 bits, as llvmpipe and D3D-class GPUs rasterise), so a sample within
#: that of an edge falls on the same side as in the GL. It matters only where samples are
#: dense near edges (``render.samples``); the snapped corners move by at most 1/512 pixel.
SUBPIXEL_STEPS = 256


def _clip_corners(stacked: _Stacked, clip_from: np.ndarray) -> np.ndarray:
    """(T, 3, 4) clip-space corners of every stacked triangle."""
    corners = stacked.corners
    homogeneous = np.concatenate([corners, np.ones((*corners.shape[:2], 1))], 2)
    return np.asarray(homogeneous @ clip_from.T)


def _snapped(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """``clip`` (..., 4) with the window positions of corners in front of the camera snapped
    to the sub-pixel grid (``SUBPIXEL_STEPS``)."""
    out = np.array(clip, dtype=np.float64)
    w = out[..., 3]
    ahead = w > 0
    for axis, size in ((0, width), (1, height)):
        with np.errstate(divide="ignore", invalid="ignore"):
            window = (out[..., axis] / w + 1.0) * (size / 2.0)
            snapped = np.round(window * SUBPIXEL_STEPS) / SUBPIXEL_STEPS
            out[..., axis] = np.where(ahead, (snapped / (size / 2.0) - 1.0) * w, out[..., axis])
    return out


#: OpenGL's standard 4x MSAA sample positions within a pixel (as Mesa uses them).
MSAA4_SAMPLES = ((0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875))


def render_exact_sphere(scene: Scene, centre: tuple[float, float, float] = (0.0, 0.0, 0.0),
                        radius: float = 1.0,
                        samples: int = 1) -> np.ndarray:
    """The analytic sphere, ray-cast per sample in float64 and shaded like the reference:
    (H, W, 4) uint8. With 4 samples, averaged in linear light as the MSAA resolve does."""
    width, height = scene.render.width, scene.render.height
    c = np.asarray(centre, dtype=np.float64)
    bounds = np.array([c - radius, c + radius])
    camera = scene_camera(scene, bounds)
    scene = with_world_lights(scene, camera)
    world_from_clip = np.linalg.inv(clip_from_world(camera, bounds, width, height))
    offsets = MSAA4_SAMPLES if samples == 4 else ((0.5, 0.5),)
    total = np.zeros((height * width, 3))
    for ox, oy in offsets:
        total += _exact_sphere_sample(scene, camera, world_from_clip, c, radius, ox, oy)
    linear = (total / len(offsets)).reshape(height, width, 3)[::-1]
    rgb = encode(linear, scene.render.color_space)
    return np.concatenate([rgb, np.full((height, width, 1), 255, np.uint8)], axis=2)


def _exact_sphere_sample(scene: Scene, camera: Camera, world_from_clip: np.ndarray, c: np.ndarray,
                         radius: float, ox: float, oy: float) -> np.ndarray:
    width, height = scene.render.width, scene.render.height
    ys, xs = np.mgrid[0:height, 0:width]
    ndc = np.stack([(xs.ravel() + ox) / width * 2 - 1, (ys.ravel() + oy) / height * 2 - 1], 1)
    far = np.concatenate([ndc, np.ones((len(ndc), 2))], 1) @ world_from_clip.T
    eye = np.asarray(camera.position, dtype=np.float64)
    d = _unit(far[:, :3] / far[:, 3:] - eye)
    oc = eye - c
    b = d @ oc
    disc = b * b - (oc @ oc - radius * radius)
    hit = disc >= 0
    t = -b[hit] - np.sqrt(disc[hit])
    P = eye + t[:, None] * d[hit]
    N = (P - c) / radius
    flip = (np.einsum("ij,ij->i", N, d[hit]) > 0) & scene.render.two_sided
    N = np.where(flip[:, None], -N, N)
    material = scene.material.over(DEFAULT_MATERIAL)
    lights = active_lights(scene.lights, material)
    diffuse, specular = light_sums(P, N, _unit(eye - P), lights, material.shininess or 0.0)
    out = np.empty((len(ndc), 3))
    out[:] = np.asarray(scene.render.background)
    out[hit] = combine(scene, material, diffuse, specular)
    return out
