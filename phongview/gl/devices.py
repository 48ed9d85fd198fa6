"""EGL devices: which one a headless context is made on.

Order of precedence for the device index:
1. ``GLCONTEXT_DEVICE_INDEX`` in the environment: glcontext reads it and it overrides the
   keyword argument (glcontext's behaviour, not phongview's);
2. an explicit ``device`` (``phongview batch --device K``);
3. ``CUDA_VISIBLE_DEVICES`` (set by Ray and SLURM): the EGL device whose
   ``EGL_NV_device_cuda`` attribute is the first visible CUDA ordinal, where the driver
   offers the extension; else that ordinal used as the EGL index;
4. device 0.
EGL itself ignores ``CUDA_VISIBLE_DEVICES``: without 3, every process lands on device 0.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
from dataclasses import dataclass
from typing import Any

EGL_EXTENSIONS = 0x3055
EGL_DRM_DEVICE_FILE_EXT = 0x3233
EGL_CUDA_DEVICE_NV = 0x323A


@dataclass(frozen=True)
class Device:
    """An EGL device: its index, extensions, DRM file and CUDA ordinal."""

    index: int
    extensions: str
    drm_file: str | None
    cuda: int | None  # the CUDA ordinal (EGL_NV_device_cuda), where the driver says

    def describe(self) -> str:
        kind = "software" if "EGL_MESA_device_software" in self.extensions else (
            f"CUDA {self.cuda}" if self.cuda is not None else (self.drm_file or "GPU"))
        return f"{self.index} ({kind})"


EGL_PLATFORM_DEVICE_EXT = 0x313F
_VOID_P = ctypes.c_void_p


def _egl() -> tuple[Any, Any] | None:
    """(libEGL, its eglQueryDevicesEXT), or None where EGL or its device extension is not
    there. The library name is glcontext's, so both use the one loaded copy."""
    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError:
        return None
    egl.eglGetProcAddress.restype = _VOID_P
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    query = _proc(egl, b"eglQueryDevicesEXT", ctypes.CFUNCTYPE(
        ctypes.c_uint, ctypes.c_int, ctypes.POINTER(_VOID_P), ctypes.POINTER(ctypes.c_int)))
    return None if query is None else (egl, query)


def _proc(egl: Any, name: bytes, prototype: Any) -> Any:
    address = egl.eglGetProcAddress(name)
    return prototype(address) if address else None


def _handles(query: Any) -> list[int]:
    count = ctypes.c_int(0)
    if not query(0, None, ctypes.byref(count)) or count.value == 0:
        return []
    handles = (_VOID_P * count.value)()
    query(count.value, handles, ctypes.byref(count))
    return [h or 0 for h in handles[:count.value]]


def list_devices() -> list[Device]:
    """The EGL devices the driver offers (empty where EGL or its device extension is not
    there)."""
    found = _egl()
    if found is None:
        return []
    egl, query = found
    string = _proc(egl, b"eglQueryDeviceStringEXT", ctypes.CFUNCTYPE(
        ctypes.c_char_p, _VOID_P, ctypes.c_int))
    attrib = _proc(egl, b"eglQueryDeviceAttribEXT", ctypes.CFUNCTYPE(
        ctypes.c_uint, _VOID_P, ctypes.c_int, ctypes.POINTER(ctypes.c_ssize_t)))
    if string is None:
        return []
    devices = []
    for index, handle in enumerate(_handles(query)):
        extensions = (string(handle, EGL_EXTENSIONS) or b"").decode()
        drm = string(handle, EGL_DRM_DEVICE_FILE_EXT) if "drm" in extensions else None
        cuda = None
        if attrib is not None and "EGL_NV_device_cuda" in extensions:
            value = ctypes.c_ssize_t(-1)
            if attrib(handle, EGL_CUDA_DEVICE_NV, ctypes.byref(value)):
                cuda = int(value.value)
        devices.append(Device(index, extensions, drm.decode() if drm else None, cuda))
    return devices


def initialise_display(index: int | None) -> None:
    """eglInitialize the display of EGL device ``index`` (None: glcontext's default, 0; and
    GLCONTEXT_DEVICE_INDEX first, as glcontext reads it), as glcontext will (nothing where
    GLCONTEXT_LINUX_LIBGL or _LIBEGL name other libraries). This is where
    the driver loads, about 30 of the 50 ms llvmpipe's context takes; glcontext's own
    eglInitialize of the same display is then a check. Does nothing where that display is
    not there: making the context reports it."""
    if os.environ.get("GLCONTEXT_LINUX_LIBGL") or os.environ.get("GLCONTEXT_LINUX_LIBEGL"):
        return  # glcontext opens other libraries: this one's display would go unused
    from_env = os.environ.get("GLCONTEXT_DEVICE_INDEX")
    if from_env:  # as glcontext reads it; a value it refuses is reported when it does
        try:
            index = int(from_env)
        except ValueError:
            return
    index = index or 0
    with contextlib.suppress(OSError):  # glcontext opens it first: loaded once, for both
        ctypes.CDLL("libGL.so.1")
    found = _egl()
    if found is None:
        return
    egl, query = found
    handles = _handles(query)
    display = _proc(egl, b"eglGetPlatformDisplayEXT", ctypes.CFUNCTYPE(
        _VOID_P, ctypes.c_uint, _VOID_P, _VOID_P))
    if display is None or not 0 <= index < len(handles):
        return
    egl.eglInitialize.argtypes = [_VOID_P, _VOID_P, _VOID_P]
    egl.eglInitialize(display(EGL_PLATFORM_DEVICE_EXT, handles[index], None), None, None)


def choose_device(device: int | None = None) -> int | None:
    """The EGL device index to ask glcontext for (None: its default), by the order above.
    One line naming the devices found for an index that does not exist."""
    from phongview.errors import ContextError

    found = list_devices()
    from_env = os.environ.get("GLCONTEXT_DEVICE_INDEX", "").strip()
    if from_env:  # glcontext's, over everything: checked as --device is
        if not from_env.isdigit():
            raise ContextError(f"GLCONTEXT_DEVICE_INDEX: expected an EGL device index, got "
                               f"{from_env!r}")
        if found and int(from_env) >= len(found):
            names = ", ".join(d.describe() for d in found)
            raise ContextError(f"no EGL device {from_env} (GLCONTEXT_DEVICE_INDEX): found "
                               f"{len(found)}: {names}")
    if device is None:
        visible = os.environ.get("CUDA_VISIBLE_DEVICES", "").split(",")[0].strip()
        if not visible.isdigit():
            return None
        mapped = [d.index for d in found if d.cuda == int(visible)]
        return mapped[0] if mapped else (int(visible) if int(visible) < len(found) else None)
    if found and not 0 <= device < len(found):
        names = ", ".join(d.describe() for d in found)
        raise ContextError(f"no EGL device {device}: found {len(found)}: {names}")
    return device
