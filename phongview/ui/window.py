"""The viewer's window: opened with an OpenGL 3.3 core context, titled after its mesh, sized
for its scene."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import glfw  # noqa: I001
import imgui_bundle  # noqa: F401  -- first: it points pyGLFW at its bundled GLFW library

from phongview.errors import PhongviewError
from phongview.scene.data import Scene
from phongview.ui.panel import PANEL_WIDTH

NO_DISPLAY = ("no display to open a window on: use 'phongview render' to write images "
              "headless, or run the viewer under Xvfb (xvfb-run phongview view) for testing")


#: Most of a screen a window opens at by itself: a scene's size beyond it is scaled down.
MAX_WINDOW = (1600, 1000)
#: The window's colour behind the panel (linear RGB, as the GL clears).
PANEL_BACKDROP = (0.06, 0.06, 0.07)


def window_size(scene: Scene, show_panel: bool) -> tuple[int, int]:
    """The window a scene opens in without --size: its view at the scene's own size (so a
    scene's camera is shown exactly as it renders), with the panel's strip beside it,
    scaled down to fit ``MAX_WINDOW``."""
    width, height = scene.render.width, scene.render.height
    shrink = min(1.0, (MAX_WINDOW[0] - (PANEL_WIDTH if show_panel else 0)) / width,
                 MAX_WINDOW[1] / height)
    view = (max(1, round(width * shrink)), max(1, round(height * shrink)))
    return (view[0] + (PANEL_WIDTH if show_panel else 0), view[1])


def title_of(scene: Scene) -> str:
    name = Path(scene.mesh.path).name if scene.mesh else "no mesh"
    return f"phongview - {name}"


def create_window(title: str, size: tuple[int, int] = (1024, 768)) -> Any:
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise PhongviewError(NO_DISPLAY)
    glfw.set_error_callback(lambda code, text: None)  # failures are reported below, once
    if not glfw.init():
        raise PhongviewError(NO_DISPLAY)
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    glfw.window_hint(glfw.SCALE_TO_MONITOR, True)  # HiDPI: framebuffer size != window size
    window = glfw.create_window(*size, title, None, None)
    if not window:
        glfw.terminate()
        raise PhongviewError("could not open an OpenGL 3.3 window (is the display's GL too old?)")
    glfw.make_context_current(window)
    glfw.swap_interval(1)
    return window
