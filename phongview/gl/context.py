"""The only place a GL context is made for headless rendering (EGL, no display needed)."""

from __future__ import annotations

import atexit
import math
import threading
import time
from typing import TYPE_CHECKING, Any

from phongview.errors import ContextError, first_line

if TYPE_CHECKING:  # moderngl itself is imported where a context is made
    import moderngl

_HINT = ("install Mesa's EGL and OpenGL drivers (Debian/Ubuntu: apt-get install libegl1 "
         "libgl1-mesa-dri) or a GPU driver with EGL")


_preparing: list[threading.Event] = []  # set when prepare_headless_context's thread is done
#: how long an interrupt (Ctrl+C, SIGTERM) waits for the driver to finish loading
INTERRUPT_WAIT_S = 10.0


def prepare_headless_context(device: int | None = None) -> None:
    """Begin the slow half of ``create_headless_context(device)`` on a daemon thread: the
    EGL display's initialisation, where the driver loads (about 30 of llvmpipe's 50 ms).
    Its ctypes calls release the GIL, so it runs beside the imports and the mesh's reading
    on the other core; moderngl's own call holds the GIL throughout, so that a thread around
    it overlapped nothing. Errors are left to ``create_headless_context`` to report."""
    if _preparing:
        return
    done = threading.Event()
    _preparing.append(done)
    atexit.register(wait_for_preparation)  # whoever started it: the process waits at exit
    threading.Thread(target=_initialise_quietly, args=(device, done), daemon=True).start()


def _initialise_quietly(device: int | None, done: threading.Event) -> None:
    from phongview.gl.devices import choose_device, initialise_display

    try:
        initialise_display(choose_device(device))
    except Exception:  # making the context reports what is wrong
        pass
    finally:
        done.set()


def wait_for_preparation() -> None:
    """Wait for ``prepare_headless_context``'s thread, if any: before the context is made,
    and before the process ends. A process that ends while the driver loads can abort or
    hang in the dynamic loader, so an interrupt (Ctrl+C, SIGTERM) while waiting is raised
    once the driver has loaded (or after INTERRUPT_WAIT_S, should it never finish)."""
    interrupted: BaseException | None = None
    deadline = math.inf
    while _preparing:
        try:
            if _preparing[0].wait(None if deadline == math.inf
                                  else max(0.0, deadline - time.monotonic())):
                _preparing.pop(0)
            else:  # a driver that does not finish: the interrupt goes on
                _preparing.clear()
        except KeyboardInterrupt as exc:
            interrupted = interrupted or exc
            deadline = min(deadline, time.monotonic() + INTERRUPT_WAIT_S)
    if interrupted is not None:
        raise interrupted


def create_headless_context(device: int | None = None) -> moderngl.Context:
    """A standalone OpenGL 3.3 core context through EGL, on the EGL device ``device`` (see
    ``gl.devices`` for the order of precedence), or ContextError with what to install."""
    from phongview.gl.devices import choose_device

    wait_for_preparation()
    index = choose_device(device)
    where: dict[str, int] = {} if index is None else {"device_index": index}
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - a broken install
        raise ContextError(f"moderngl is not importable ({exc}); pip install moderngl") from None
    try:
        # The usual library names first: left unnamed, glcontext runs ldconfig to find them.
        names = {"libgl": "libGL.so.1", "libegl": "libEGL.so.1"}
        ctx = moderngl.create_standalone_context(require=330, backend="egl",  # type: ignore[arg-type]
                                                 **names, **where)  # type: ignore[arg-type]
    except Exception:
        try:
            ctx = moderngl.create_standalone_context(require=330, backend="egl",  # type: ignore[arg-type]
                                                     **where)  # type: ignore[arg-type]
        except Exception as exc:
            raise ContextError(f"no OpenGL 3.3 context through EGL ({first_line(exc)}); "
                               f"{_HINT}") from None
    _leave(ctx)
    _live[0] += 1
    return ctx


_live = [0]  # headless contexts made by create_headless_context and not yet released


def release_headless_context(ctx: moderngl.Context) -> None:
    """Release a context that ``create_headless_context`` made."""
    ctx.release()
    _live[0] -= 1


def live_headless_contexts() -> int:
    """How many contexts ``create_headless_context`` has made that are not released: what a
    leak test counts."""
    return _live[0]


def _leave(ctx: moderngl.Context) -> None:
    """Make ``ctx`` not current (its users enter it with ``with ctx:``). An EGL context left
    current in a thread makes a later GLX window's glXMakeCurrent fail with BadAccess, which
    Xlib answers by ending the process: a Renderer made before a viewer window would kill it.
    glcontext's exit restores the context current before its enter: none, here."""
    backend = getattr(getattr(ctx, "mglo", None), "_context", None)
    if backend is not None and hasattr(backend, "__exit__"):
        backend.__exit__()


def attach_to_current_context() -> moderngl.Context:
    """A moderngl context for the GL context current on this thread (a window's)."""
    import moderngl

    try:
        return moderngl.create_context(require=330)
    except Exception as exc:
        raise ContextError(f"the window has no OpenGL 3.3 context ({first_line(exc)})") from None


def gl_function(ctx: moderngl.Context, name: str, prototype: Any) -> Any | None:
    """The GL entry point ``name`` as a ctypes function of ``prototype`` (a CFUNCTYPE), from
    moderngl's own loader, for the few calls moderngl does not wrap; None where the loader is
    not reachable or gives a null pointer (calling that would crash the process)."""
    try:
        address = ctx.mglo._context.load(name)
    except (AttributeError, TypeError, ValueError):
        return None
    return prototype(address) if address else None
