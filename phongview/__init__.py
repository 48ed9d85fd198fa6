"""phongview: Phong-lit triangle meshes, headless (EGL) or in a window.

    import phongview
    scene = phongview.load_scene("scene.toml")
    with phongview.Renderer() as renderer:
        image = renderer.render(scene)      # (H, W, 4) uint8, row 0 at the top
"""

from __future__ import annotations

from phongview.api.render import register_notebook_display, render
from phongview.errors import ContextError, MeshError, PhongviewError, SceneError
from phongview.gl.renderer import Renderer
from phongview.io.output import save_scene
from phongview.scene.data import (
    Aids,
    AmbientLight,
    Camera,
    DirectionalLight,
    Framing,
    InMemoryMesh,
    Material,
    MeshSource,
    PointLight,
    RenderSettings,
    Scene,
    materials,
)
from phongview.scene.file import as_scene, default_scene, load_scene

__all__ = [
    "Aids", "AmbientLight", "Camera", "ContextError", "DirectionalLight", "Framing", "Material",
    "MeshError", "MeshSource", "PhongviewError", "PointLight", "RenderSettings", "Renderer",
    "Scene", "SceneError", "load_scene", "render", "save_scene", "as_scene", "default_scene",
    "InMemoryMesh", "turntable", "render_many", "show", "materials", "probe", "pick",
]
register_notebook_display()
__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    # The clip machinery (threads, encoders) loads only when asked for: a one-shot render
    # does not pay for it.
    if name == "turntable":
        from phongview.api.motion import turntable

        return turntable
    if name == "show":
        from phongview.ui.notebook import show

        return show
    if name == "probe":
        from phongview.api.probe import probe

        return probe
    if name == "pick":
        from phongview.api.pick import pick

        return pick
    if name == "render_many":
        from phongview.batch.many import render_many

        return render_many
    raise AttributeError(f"module 'phongview' has no attribute {name!r}")
