"""One-call rendering for scripts and notebooks: ``phongview.render(obj, **settings)``."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

from phongview.scene.data import Scene

if TYPE_CHECKING:
    from PIL import Image


def render(obj: Any, **settings: Any) -> Image.Image:
    """Render ``obj`` once, in a fresh context, as a PIL image (RGBA; it shows itself in a
    notebook). ``obj``: a mesh file's path (anything ``phongview render`` reads), a scene
    file's path, a ``Scene``, a ``trimesh.Trimesh`` or ``trimesh.Scene``, or a ``(vertices,
    faces)`` pair (with ``normals=``, ``colors=``, ``uvs=`` and ``texture=``).

    ``settings``: ``width``, ``height``, ``msaa``, ``view``, ``up``, ``background``,
    ``color_space``, ``two_sided``, ``shading``, ``material`` (a ``Material`` or a dict),
    ``ambient``, ``lights``, ``camera``. The defaults are ``phongview render MESH``'s: the
    same mesh gives the same pixels from Python and from the CLI at the same size.
    """
    from PIL import Image

    from phongview.gl.renderer import Renderer

    with Renderer() as renderer:
        return Image.fromarray(renderer.render(obj, **settings), "RGBA")


def _scene_png(scene: Scene) -> bytes:
    """A ``Scene`` as PNG bytes, for notebooks' rich display (rendered at its own size)."""
    import io

    buffer = io.BytesIO()
    render(scene).save(buffer, format="PNG")
    return buffer.getvalue()


def register_notebook_display() -> None:
    """Show ``Scene``s as their image in IPython and Jupyter (VS Code, nbviewer and GitHub
    show the PNG the notebook stores). Does nothing outside IPython; the scene layer stays
    free of rendering."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    if shell is not None:
        formatter = shell.display_formatter.formatters["image/png"]
        formatter.for_type(Scene, _scene_png)
