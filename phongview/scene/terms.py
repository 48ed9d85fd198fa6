"""One term of the Phong model alone, as a scene: what ``render.show`` asks for.

    I = k_a i_a + sum_lights (k_d i_d max(N.L, 0) + k_s i_s max(R.V, 0)^alpha)

- ``ambient``: k_a i_a, with the surface's own colour (texture, vertex colours) as the total
  uses it: the scene with no lights.
- ``diffuse``: sum k_d i_d max(N.L, 0): no ambient light, k_s = 0.
- ``specular``: sum k_s i_s max(R.V, 0)^alpha (zero where N.L <= 0): no ambient, k_d = 0.
- ``light:N``: light N's diffuse and specular terms: no ambient light, that light alone.

Each in linear light (the colour space ``linear``), so that the term images add up to the
total's linear image wherever the total is not clamped. Both renderers (the GL one and the
float64 reference) draw the scene this gives: one definition, and every term an ordinary
program variant (a term that is off is a define, not a branch).
"""

from __future__ import annotations

import dataclasses

from phongview.scene.data import AmbientLight, Scene

BLACK = (0.0, 0.0, 0.0)
#: The terms in the order the model adds them (``--terms``' strip, ``--show all``).
TERMS = ("ambient", "diffuse", "specular")


def term_scene(scene: Scene) -> Scene:
    """``scene`` as the one term its ``render.show`` names (itself for ``total``)."""
    show = scene.render.show
    if show == "total":
        return scene
    render = dataclasses.replace(scene.render, show="total", color_space="linear")
    unlit = dataclasses.replace(scene, ambient=AmbientLight(BLACK), render=render)
    if show == "ambient":
        return dataclasses.replace(scene, lights=(), render=render)
    if show == "diffuse":
        return dataclasses.replace(unlit, material=dataclasses.replace(
            scene.material, specular=BLACK))
    if show == "specular":
        return dataclasses.replace(unlit, material=dataclasses.replace(
            scene.material, diffuse=BLACK))
    return dataclasses.replace(unlit, lights=(scene.lights[int(show.removeprefix("light:"))],))


def showing(scene: Scene, show: str) -> Scene:
    """``scene`` set to show ``show`` (validated as a scene's field)."""
    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, show=show))


def encoding_of(scene: Scene) -> str:
    """The colour space ``scene``'s image is encoded in: linear for a term alone."""
    return term_scene(scene).render.color_space
