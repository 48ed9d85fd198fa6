"""The only place a GL context is made for headless rendering (EGL, no display needed)."""

from __future__ import annotations

from typing import Any

from .errors import ContextError

_HINT = ("install Mesa's EGL and OpenGL drivers (Debian/Ubuntu: apt-get install libegl1 "
         "libgl1-mesa-dri) or a GPU driver with EGL")


def create_headless_context() -> Any:
    """A standalone OpenGL 3.3 core context through EGL, or ContextError with what to install."""
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - a broken install
        raise ContextError(f"moderngl is not importable ({exc}); pip install moderngl") from None
    try:
        # The usual library names first: left unnamed, glcontext runs ldconfig to find them.
        names = {"libgl": "libGL.so.1", "libegl": "libEGL.so.1"}
        return moderngl.create_standalone_context(require=330, backend="egl",  # type: ignore[arg-type]
                                                  **names)  # type: ignore[arg-type]
    except Exception:
        pass
    try:
        return moderngl.create_standalone_context(require=330, backend="egl")  # type: ignore[arg-type]
    except Exception as exc:
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ContextError(f"no OpenGL 3.3 context through EGL ({detail}); {_HINT}") from None


def attach_to_current_context() -> Any:
    """A moderngl context for the GL context current on this thread (a window's)."""
    import moderngl

    try:
        return moderngl.create_context(require=330)
    except Exception as exc:
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ContextError(f"the window has no OpenGL 3.3 context ({detail})") from None
