"""Showing a window's frame: the whole of it, or only the part that changed.

Under Xvfb and other software X servers, a swap copies the whole window to the server
(``XPutImage``): 10-12 ms of a 1280x800 frame on this machine, most of a panel-only redraw.
Where GLX has ``GLX_MESA_copy_sub_buffer`` (Mesa's software drivers do), a frame that changed
only the panel's windows copies just their rectangles (3.7 ms for a 330x800 strip). The frame
itself is drawn whole into the back buffer as always; only the copy to the screen is smaller.
"""

from __future__ import annotations

import ctypes
from typing import Any

import glfw  # noqa: I001
import imgui_bundle  # noqa: F401  -- first: it points pyGLFW at its bundled GLFW library
from imgui_bundle import imgui

Rect = tuple[float, float, float, float]  # x0, y0, x1, y1: window pixels, y down


def _copy_sub_buffer(window: Any) -> Any | None:
    """``glXCopySubBufferMESA`` bound to ``window``'s display and drawable, or None where
    the window is not a GLX one or the extension is missing."""
    try:
        if glfw.get_platform() != glfw.PLATFORM_X11:
            return None
        display = glfw.get_x11_display()  # type: ignore[no-untyped-call]
        drawable = glfw.get_glx_window(window)
        gl = ctypes.CDLL("libGL.so.1")
    except (AttributeError, OSError, glfw.GLFWError):
        return None
    gl.glXQueryExtensionsString.restype = ctypes.c_char_p
    gl.glXQueryExtensionsString.argtypes = [ctypes.c_void_p, ctypes.c_int]
    names = gl.glXQueryExtensionsString(display, 0) or b""
    if not display or not drawable or b"GLX_MESA_copy_sub_buffer" not in names.split():
        return None
    gl.glXGetProcAddressARB.restype = ctypes.c_void_p
    gl.glXGetProcAddressARB.argtypes = [ctypes.c_char_p]
    address = gl.glXGetProcAddressARB(b"glXCopySubBufferMESA")
    if not address:
        return None
    prototype = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int,
                                 ctypes.c_int, ctypes.c_int, ctypes.c_int)
    copy = prototype(address)
    return lambda x, y, w, h: copy(display, drawable, x, y, w, h)


def imgui_rects() -> list[Rect]:
    """The rectangles of ImGui's windows drawn this frame (the panel, a list, a tooltip)."""
    rects = []
    for window in imgui.get_current_context().windows:
        if window.active and not window.hidden:
            rects.append((window.pos.x, window.pos.y, window.pos.x + window.size.x,
                          window.pos.y + window.size.y))
    return rects


class Swapper:
    """Shows each frame of ``window``: a swap, or a copy of the damaged rectangle only, the
    one around ImGui's windows of this frame and the last (what a closed list leaves)."""

    def __init__(self, window: Any) -> None:
        self.window = window
        self._copy = _copy_sub_buffer(window)
        self._last: list[Rect] = []
        self._now: list[Rect] = []

    @property
    def partial(self) -> bool:
        """Whether a part of the window can be shown alone."""
        return self._copy is not None

    def damage(self) -> Rect | None:
        """The rectangle (window pixels, y down) around ImGui's windows of this frame (laid
        out: after ``imgui.render``) and of the last one; None where there are none."""
        self._now = imgui_rects()
        rects = self._last + self._now
        if not rects:
            return None
        return (min(r[0] for r in rects), min(r[1] for r in rects),
                max(r[2] for r in rects), max(r[3] for r in rects))

    def gl_rect(self, damage: Rect) -> tuple[int, int, int, int]:
        """``damage`` in framebuffer pixels as GL takes them: x, y from the bottom, w, h."""
        win_w, win_h = glfw.get_window_size(self.window)
        fb_w, fb_h = glfw.get_framebuffer_size(self.window)
        sx, sy = fb_w / max(win_w, 1), fb_h / max(win_h, 1)
        x0, y0 = max(0, int(damage[0] * sx)), max(0, int(damage[1] * sy))
        x1, y1 = min(fb_w, int(damage[2] * sx + 1)), min(fb_h, int(damage[3] * sy + 1))
        return x0, fb_h - y1, max(0, x1 - x0), max(0, y1 - y0)

    def show(self, damage: Rect | None) -> str:
        """Show the frame just drawn: the whole window (``damage`` None), or the damaged
        rectangle; "whole" or "part"."""
        self._last = self._now
        if damage is None or self._copy is None:
            glfw.swap_buffers(self.window)
            return "whole"
        x, y, w, h = self.gl_rect(damage)
        if w > 0 and h > 0:
            self._copy(x, y, w, h)
        return "part"
