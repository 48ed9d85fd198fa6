"""phongview: Phong-lit triangle meshes, headless (EGL) or in a window.

    import phongview
    scene = phongview.load_scene("scene.toml")
    with phongview.Renderer() as renderer:
        image = renderer.render(scene)      # (H, W, 4) uint8, row 0 at the top
"""

from __future__ import annotations

from .api import render
from .errors import ContextError, MeshError, PhongviewError, SceneError
from .renderer import Renderer
from .scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Framing,
    Material,
    MeshSource,
    PointLight,
    RenderSettings,
    Scene,
)
from .scenefile import load_scene, save_scene

__all__ = [
    "AmbientLight", "Camera", "ContextError", "DirectionalLight", "Framing", "Material",
    "MeshError", "MeshSource", "PhongviewError", "PointLight", "RenderSettings", "Renderer",
    "Scene", "SceneError", "load_scene", "render", "save_scene",
]
__version__ = "0.1.0"
