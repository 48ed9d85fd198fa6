"""The headless context's early start: the EGL display initialised on a thread while the
mesh loads (gl.context.prepare_headless_context), and what must not change with it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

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
    # device 0, as the script checks: nothing in the environment points elsewhere
    env = {k: v for k, v in os.environ.items()
           if k not in ("CUDA_VISIBLE_DEVICES", "GLCONTEXT_DEVICE_INDEX")}

    def state(how: str) -> str:
        return subprocess.run([sys.executable, "-c", DISPLAY_STATE, how], capture_output=True,
                              text=True, check=True, timeout=60, env=env).stdout.split()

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
    devices.initialise_display(None)  # nothing raised: making the context says what is wrong


def test_a_device_past_the_last_is_left_to_the_context_to_report(needs_gl, monkeypatch):
    monkeypatch.delenv("GLCONTEXT_DEVICE_INDEX", raising=False)
    devices.initialise_display(99)  # nothing raised: create_headless_context names it


def test_other_libraries_or_a_bad_index_from_the_environment_prepare_nothing(monkeypatch):
    """glcontext opens the libraries GLCONTEXT_LINUX_LIBGL/_LIBEGL name, and reads
    GLCONTEXT_DEVICE_INDEX with int(): the preparation follows, or does nothing."""
    opened: list[str] = []
    monkeypatch.setattr(devices, "_egl", lambda: opened.append("egl"))
    monkeypatch.setattr(devices.ctypes, "CDLL", lambda name, *a, **k: opened.append(name))
    for name, value in (("GLCONTEXT_LINUX_LIBEGL", "/opt/other/libEGL.so"),
                        ("GLCONTEXT_LINUX_LIBGL", "/opt/other/libGL.so"),
                        ("GLCONTEXT_DEVICE_INDEX", "one")):
        with monkeypatch.context() as env:
            env.setenv(name, value)
            devices.initialise_display(0)
        assert opened == [], name
    monkeypatch.setenv("GLCONTEXT_DEVICE_INDEX", " 1")  # int(" 1") == 1, as glcontext reads
    devices.initialise_display(0)
    assert opened == ["libGL.so.1", "egl"]


def test_an_interrupt_while_waiting_is_raised_once_the_driver_has_loaded(monkeypatch):
    """Found by a review: an interrupted join forgot the thread, and a process that ends
    while the driver loads can abort or hang in the dynamic loader."""
    loaded = threading.Event()

    def slow_driver(index: int | None) -> None:
        time.sleep(0.6)
        loaded.set()

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(devices, "initialise_display", slow_driver)
    monkeypatch.setattr(context, "_preparing", [])
    previous = signal.signal(signal.SIGALRM, interrupt)
    try:
        context.prepare_headless_context()
        signal.setitimer(signal.ITIMER_REAL, 0.1)
        with pytest.raises(KeyboardInterrupt):
            context.wait_for_preparation()
        assert loaded.is_set() and context._preparing == []  # raised after, not during
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
