"""``phongview.pick(obj, x, y, **settings)``: the surface point, triangle and nearest vertex
that a pixel shows, from the GL's depth buffer refined in float64 (``model.pick``)."""

from __future__ import annotations

from typing import Any

from phongview.errors import PhongviewError
from phongview.model.pick import Pick, pick_at


def pick(obj: Any, x: int, y: int, **settings: Any) -> Pick:
    """What pixel (x, y) (row 0 at the top) of ``obj`` (anything ``phongview.render`` takes,
    with its settings) shows: the point on the surface, its triangle, and the triangle's
    nearest vertex with its index. One line, as a ``PhongviewError``, for a pixel outside
    the image or on the background."""
    from phongview.gl.renderer import Renderer
    from phongview.io.loading import load_mesh
    from phongview.scene.file import as_scene

    scene = as_scene(obj, **settings)
    width, height = scene.render.width, scene.render.height
    if not (0 <= int(x) < width and 0 <= int(y) < height):
        raise PhongviewError(f"pixel {x},{y} is outside the {width}x{height} image")
    if scene.mesh is None:
        raise PhongviewError("the scene has no mesh")
    mesh = load_mesh(scene.mesh)
    with Renderer() as renderer:
        depth, _ = renderer.render_aovs(scene, mesh)
    found = pick_at(scene, mesh, int(x), int(y), float(depth[int(y), int(x)]))
    if found is None:
        raise PhongviewError(f"no surface at pixel {x},{y}")
    return found
