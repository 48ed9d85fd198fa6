"""The headless context's early start: the EGL display initialised on a thread while the
mesh loads (gl.context.prepare_headless_context), and what must not change with it."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np

from phongview.gl import context, devices

# In a fresh process, so that nothing has initialised the display yet.
DISPLAY_STATE = textwrap.dedent("""
    import ctypes, sys
    from phongview.gl import devices
    egl, query = devices._egl()
    get = devices._proc(egl, b"eglGetPlatformDisplayEXT", ctypes.CFUNCTYPE(
        ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p))
    display = get(devices.EGL_PLATFORM_DEVICE_EXT, devices._handles(query)[0], None)
    egl.eglQueryString.restype = ctypes.c_char_p
    egl.eglQueryString.argtypes = [ctypes.c_void_p, ctypes.c_int]
    before = egl.eglQueryString(display, 0x3053)  # EGL_VENDOR: NULL until initialised
    if sys.argv[1] == "prepare":
        from phongview.gl.context import prepare_headless_context, wait_for_preparation
        prepare_headless_context()
        wait_for_preparation()
    print(before is None, egl.eglQueryString(display, 0x3053) is not None)
""")


def test_preparing_initialises_the_display_glcontext_uses(needs_gl):
    def state(how: str) -> str:
        return subprocess.run([sys.executable, "-c", DISPLAY_STATE, how], capture_output=True,
                              text=True, check=True, timeout=60).stdout.split()

    assert state("prepare") == ["True", "True"]  # uninitialised before, initialised after
    assert state("leave") == ["True", "False"]   # and only by the preparation


RENDER = textwrap.dedent("""
    import sys
    import numpy as np
    from phongview.gl.context import prepare_headless_context
    from phongview.gl.renderer import Renderer
    from phongview.scene.file import default_scene
    prepare_headless_context()
    with Renderer() as renderer:
        np.save(sys.argv[1], renderer.render(default_scene(), width=64, height=48))
""")


def test_a_prepared_context_draws_the_same_pixels(needs_gl, gl, tmp_path):
    from phongview.scene.file import default_scene

    out = tmp_path / "prepared.npy"
    subprocess.run([sys.executable, "-c", RENDER, str(out)], check=True, timeout=120)
    expected = gl.render(default_scene(), width=64, height=48)
    assert np.array_equal(np.load(out), expected)


def test_preparing_is_silent_where_egl_is_missing(monkeypatch):
    def missing(name: str, *args: object, **kwargs: object) -> None:
        raise OSError(f"{name}: cannot open shared object file")

    monkeypatch.setattr(devices.ctypes, "CDLL", missing)
    monkeypatch.setattr(context, "_early", [])
    context.prepare_headless_context()
    assert len(context._early) == 1
    context.wait_for_preparation()  # the thread ended quietly: nothing raised, nothing left
    assert context._early == []


def test_a_device_past_the_last_is_left_to_the_context_to_report():
    devices.initialise_display(99)  # nothing raised: create_headless_context names it
