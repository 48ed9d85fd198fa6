"""One-off rendering for scripts: ``phongview.render(...)`` returns a PIL image."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from phongview.scene.data import Scene
from phongview.scene.file import load_scene

if TYPE_CHECKING:
    from PIL import Image


def render(scene: Scene | str | os.PathLike[str]) -> Image.Image:
    """Render a ``Scene`` (or a scene file's path) once, in a fresh context."""
    from PIL import Image

    from phongview.gl.renderer import Renderer

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    with Renderer() as renderer:
        return Image.fromarray(renderer.render(scene), "RGBA")
