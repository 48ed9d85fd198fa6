"""Shared test helpers: scenes with a known answer and image comparison."""

from __future__ import annotations

import numpy as np

import phongview

#: The core's accuracy bound: GL and the float64 reference agree to one 8-bit level.
BOUND_LSB = 1

MATERIAL = phongview.Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.6, 0.5, 0.4),
                              specular=(0.5, 0.5, 0.5), shininess=20.0)


def interior(covered: np.ndarray, margin: int = 1) -> np.ndarray:
    """Pixels whose (2*margin+1)^2 neighbourhood is all covered: away from the silhouette."""
    out = covered.copy()
    h, w = covered.shape
    for dy in range(-margin, margin + 1):
        for dx in range(-margin, margin + 1):
            shifted = np.zeros_like(covered)
            shifted[max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)] = \
                covered[max(-dy, 0):h + min(-dy, 0), max(-dx, 0):w + min(-dx, 0)]
            out &= shifted
    return out


def max_error(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> int:
    """Largest per-channel difference in 8-bit levels (RGB), over ``mask`` if given."""
    diff = np.abs(a[..., :3].astype(np.int16) - b[..., :3].astype(np.int16)).max(axis=-1)
    return int(diff[mask].max() if mask is not None else diff.max())


def scene(color_space: str = "linear", lights=None, camera=None, material=MATERIAL,
          size=(200, 150), **render) -> phongview.Scene:
    if lights is None:
        lights = (phongview.DirectionalLight(direction=(0.2, 0.1, -1.0)),
                  phongview.PointLight(position=(0.6, 0.8, 1.5), diffuse=(0.5, 0.4, 0.3),
                                       specular=(0.8, 0.8, 0.8)))
    settings = {"width": size[0], "height": size[1], "msaa": 0, "color_space": color_space}
    settings.update(render)
    return phongview.Scene(
        material=material, ambient=phongview.AmbientLight((0.2, 0.2, 0.2)), lights=lights,
        camera=camera or phongview.Camera(position=(0.3, 0.2, 3.0), target=(0.0, 0.0, 0.0)),
        render=phongview.RenderSettings(**settings))
