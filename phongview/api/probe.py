"""``phongview.probe(obj, x, y, **settings)``: the Phong model at one pixel, from the float64
reference (``model.probe``), with the GL image's pixel there beside it."""

from __future__ import annotations

import dataclasses
from typing import Any

from phongview.errors import PhongviewError
from phongview.model.probe import NoSurface, Probe, probe_reference


def probe(obj: Any, x: int, y: int, **settings: Any) -> Probe:
    """The surface point pixel (x, y) (row 0 at the top) of ``obj`` (anything
    ``phongview.render`` takes, with its settings) sees: its triangle, barycentric
    coordinates, N, V, each light's L, R, N.L, R.V, power and terms, the ambient term, the
    total before and after the clamp, the 8-bit value, and the GL's pixel (``gl``). One
    line, as a ``PhongviewError``, for a pixel outside the image or on the background."""
    from phongview.gl.renderer import Renderer
    from phongview.io.loading import load_mesh
    from phongview.scene.file import as_scene

    scene = as_scene(obj, **settings)
    if scene.mesh is None:
        raise PhongviewError("the scene has no mesh")
    mesh = load_mesh(scene.mesh)
    try:
        found = probe_reference(scene, mesh, int(x), int(y))
    except NoSurface as exc:
        raise PhongviewError(str(exc)) from None
    except ValueError as exc:  # outside the image
        raise PhongviewError(str(exc)) from None
    with Renderer() as renderer:
        pixel = renderer.render(scene, mesh)[int(y), int(x)]
    return dataclasses.replace(found, gl=(int(pixel[0]), int(pixel[1]), int(pixel[2])))
