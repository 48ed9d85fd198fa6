"""The aids' GL side (``model.aids`` defines them): each surface's corner texture for the
edges, the section plane's uniforms, the ground grid's quad, and the axis triad's lines.
Made only for a scene that has the aid on; the Renderer owns and releases them."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np

from phongview.geometry.edges import feature_edges
from phongview.geometry.mesh import Mesh, Surface
from phongview.gl.gpu import render_positions
from phongview.model.aids import GRID_COLOR, GRID_REACH, clip_plane, grid_plane
from phongview.scene.data import DEFAULT_CREASE_ANGLE, Scene

if TYPE_CHECKING:
    import moderngl

    from phongview.gl.gpu import GpuMesh, GpuSurface

#: Texels a row of the corner texture (phong.frag's CORNER_ROW): 3 a triangle.
CORNER_ROW = 4096


def edge_mode(scene: Scene) -> tuple[str, float]:
    """(edges mode, crease angle) that a surface's corner texture is made for."""
    crease = DEFAULT_CREASE_ANGLE
    if scene.mesh is not None and scene.mesh.crease_angle is not None:
        crease = scene.mesh.crease_angle
    return scene.aids.edges, crease if scene.aids.edges == "feature" else 0.0


def corner_texture(ctx: moderngl.Context, surface: Surface, gpu_surface: GpuSurface,
                   uploaded: GpuMesh, mode: tuple[str, float]) -> moderngl.Texture:
    """The surface's corners in draw order (the uploaded index buffer's, which may be
    reordered), three RGBA32F texels a triangle: render-space position, and 1 in w where the
    edge to the next corner is drawn. Kept on the GPU surface per mode."""
    if mode in gpu_surface.aids:
        return cast("moderngl.Texture", gpu_surface.aids[mode])
    indices = np.frombuffer(gpu_surface.index_buffer.read(), dtype=np.uint32).reshape(-1, 3)
    drawn = (feature_edges(surface.positions, indices, mode[1]) if mode[0] == "feature"
             else np.ones(indices.shape, dtype=bool))
    count = 3 * len(indices)
    rows = max(1, -(-count // CORNER_ROW))
    texels = np.zeros((rows * CORNER_ROW, 4), dtype=np.float32)
    corners = surface.positions[indices.ravel()]
    texels[:count, :3] = render_positions(corners, uploaded.centre, uploaded.radius)
    texels[:count, 3] = drawn.ravel()
    texture = ctx.texture((CORNER_ROW, rows), 4, texels.tobytes(), dtype="f4")
    texture.filter = (0x2600, 0x2600)  # GL_NEAREST: fetched, never filtered
    gpu_surface.aids[mode] = texture
    return texture


#: A point cloud's spheres (``Surface.point_radius``) are at least this many pixels across.
POINT_MIN_PIXELS = 3.0


def point_uniforms(scene: Scene, surface: Surface, camera: Any, height: int,
                   pixel_scale: int = 1) -> dict[str, Any]:
    """u_point_size (a fixed diameter in pixels, the sphere's at w = 1) and the camera's
    basis for the spheres' normals."""
    import math

    from phongview.model.transforms import view_from_world

    if scene.render.point_size > 0:
        fixed = float(scene.render.point_size) * pixel_scale
        size = (fixed, 0.0, fixed)
    else:
        size = (0.0, surface.point_radius * height / math.tan(math.radians(camera.fov_y) / 2.0),
                POINT_MIN_PIXELS * pixel_scale)
    rotation = np.ascontiguousarray(view_from_world(camera)[:3, :3], dtype=np.float32)
    return {"u_point_size": size, "u_world_from_view": rotation.tobytes()}  # (GLSL: R^T)


def line_quads(ctx: moderngl.Context, surface: Surface, gpu_surface: GpuSurface,
               uploaded: GpuMesh) -> moderngl.Buffer:
    """A line set's segments as 6 vertices each (start, end, corner, colour), in render
    space, kept on the GPU surface."""
    if "quads" in gpu_surface.aids:
        return cast("moderngl.Buffer", gpu_surface.aids["quads"])
    segments = np.frombuffer(gpu_surface.index_buffer.read(), dtype=np.uint32).reshape(-1, 2)
    render = render_positions(surface.positions, uploaded.centre, uploaded.radius)
    colors = (np.ones_like(render) if surface.colors is None
              else np.asarray(surface.colors, dtype=np.float32))
    corners = np.array([[0, -1], [1, -1], [1, 1], [0, -1], [1, 1], [0, 1]], dtype=np.float32)
    count = len(segments)
    data = np.empty((count, 6, 11), dtype=np.float32)
    data[..., 0:3] = render[segments[:, 0]][:, None]
    data[..., 3:6] = render[segments[:, 1]][:, None]
    data[..., 6:8] = corners
    ends = np.where(corners[:, 0] > 0.5, 1, 0)
    data[..., 8:11] = colors[segments[:, ends]]
    buffer = ctx.buffer(data.tobytes())
    gpu_surface.aids["quads"] = buffer
    return buffer


def edge_uniforms(scene: Scene, size: tuple[int, int], pixel_scale: int = 1) -> dict[str, Any]:
    return {"u_target_size": (float(size[0]), float(size[1])),
            "u_edge_width": scene.aids.edge_width * pixel_scale,
            "u_edge_color": tuple(float(c) for c in np.clip(scene.aids.edge_color, 0, 1))}


def clip_uniforms(scene: Scene, mesh: Mesh, uploaded: GpuMesh) -> dict[str, Any]:
    """The section plane in render space (P_world = centre + radius P_render), and the cap's
    colour and ambient light."""
    plane = clip_plane(scene.aids, mesh.view_bounds)
    assert plane is not None
    normal, offset = plane[:3], plane[3]
    render_plane = np.r_[normal * uploaded.radius, float(normal @ uploaded.centre) + offset]
    return {"u_clip_plane": tuple(float(v) for v in render_plane),
            "u_cap_color": tuple(float(c) for c in np.clip(scene.aids.cap_color, 0, 1)),
            "u_ambient_light": tuple(float(c) for c in scene.ambient.color)}


def grid_quad(scene: Scene, mesh: Mesh, uploaded: GpuMesh) -> tuple[np.ndarray, dict[str, Any]]:
    """(vertices (6, 5) float32: render-space position and cell, uniforms) of the grid."""
    bounds = mesh.view_bounds
    axis, _, height, spacing = grid_plane(bounds, scene.framing.up)
    across = [a for a in range(3) if a != axis]
    centre = (bounds[0] + bounds[1]) / 2.0
    extent = float(np.linalg.norm(bounds[1] - bounds[0])) or 1.0
    reach = GRID_REACH * extent
    corners = []
    for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, -1), (1, 1), (-1, 1)):
        world = centre.copy()
        world[axis] = height
        world[across[0]] += su * reach
        world[across[1]] += sv * reach
        cell = world[across] / spacing
        corners.append(np.r_[(world - uploaded.centre) / uploaded.radius, cell])
    background = tuple(float(c) for c in np.clip(scene.render.background, 0, 1))
    uniforms = {"u_background": background, "u_line_color": GRID_COLOR,
                "u_centre_cell": tuple(float(c) for c in centre[across] / spacing),
                "u_reach_cells": reach / spacing}
    return np.asarray(corners, dtype=np.float32), uniforms
