"""Files phongview writes for a user: images and scene files, each written atomically (a
complete file or none, see ``phongview.io.atomic``)."""

from __future__ import annotations

import io
import os
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from phongview.errors import PhongviewError
from phongview.io.atomic import write_atomic
from phongview.scene.data import Scene
from phongview.scene.file import scene_to_toml

#: zlib level for PNGs, by measurement on a 1080p RGBA render of the default scene (the frame:
#: 71 ms): level 1 takes 50 ms for 317 KiB, Pillow's default 6 takes 97 ms for 220 KiB,
#: 9 takes 449 ms. Level 1 keeps compression shorter than rendering.
PNG_COMPRESS_LEVEL = 1
#: zlib's strategy for PNGs: run-length matches only. On renders (flat background, smooth
#: shading, each row filtered against the one above) it is 15-20% smaller than the default
#: strategy at level 1 and 5-8% faster (best of 10: the cow at 1080p 213 against 266 KiB,
#: a 256x256 batch view 19 against 23 KiB).
PNG_COMPRESS_TYPE = zlib.Z_RLE


#: Output formats by extension: (Pillow format, whether it keeps alpha).
IMAGE_FORMATS: dict[str, tuple[str, bool]] = {
    ".png": ("PNG", True), ".jpg": ("JPEG", False), ".jpeg": ("JPEG", False),
    ".webp": ("WEBP", True), ".tif": ("TIFF", True), ".tiff": ("TIFF", True),
}
#: JPEG and lossy WebP quality: high enough that banding on smooth shading does not show.
LOSSY_QUALITY = 95


def image_format(path: Path) -> tuple[str, bool]:
    """(Pillow format, keeps alpha) for ``path``'s extension; one line for any other."""
    found = IMAGE_FORMATS.get(path.suffix.lower())
    if found is None:
        known = ", ".join(sorted({k.lstrip(".") for k in IMAGE_FORMATS}))
        raise PhongviewError(f"cannot write {path.name}: unknown image extension "
                             f"{path.suffix or '(none)'!r} (known: {known})")
    return found


def write_image(path: Path, rgba: np.ndarray, color_space: str = "srgb",
                transparent: bool = False) -> None:
    """Write an (H, W, 4) uint8 image atomically (or (H, W, 3), or (H, W) for one channel),
    in the format ``path``'s extension names: RGBA for a ``transparent`` render (where the
    format keeps alpha), else RGB. PNGs say how to read their values: an sRGB chunk for sRGB
    output, gAMA 1.0 for linear."""
    write_atomic(path, encode_image(path, rgba, color_space, transparent))


def encode_image(path: Path, rgba: np.ndarray, color_space: str = "srgb",
                 transparent: bool = False) -> bytes:
    """The bytes ``write_image`` writes to ``path`` (its format from its extension)."""
    from PIL import Image

    fmt, alpha = image_format(path)  # an unknown extension: one line
    array = channels_to_write(np.asarray(rgba), keep_alpha=transparent and alpha)
    image = Image.fromarray(array, "L" if array.ndim == 2 else "RGBA" if array.shape[2] == 4
                            else "RGB")
    options: dict[str, Any] = {}
    if fmt == "PNG":
        options = {"compress_level": PNG_COMPRESS_LEVEL, "compress_type": PNG_COMPRESS_TYPE,
                   "pnginfo": _png_colour(color_space)}
    elif fmt == "JPEG":
        options["quality"] = LOSSY_QUALITY
    elif fmt == "WEBP":
        options["lossless"] = True
    elif fmt == "TIFF":
        options["dpi"] = (72, 72)  # Pillow's default, 1 dpi, printed a 800x600 image 20 m wide
    return _encoded(image, path, options)


def _encoded(image: Any, path: Path, options: dict[str, Any]) -> bytes:
    """The file's bytes, encoded in memory: then a full disk is an error of the write (Pillow,
    writing to a descriptor itself, left a cut JPEG and said nothing). The buffer carries
    ``path``'s name, from whose suffix Pillow takes the format and imports that format's
    plugin alone: given a format, it first imports its five common ones (10 ms here)."""
    buffer = io.BytesIO()
    buffer.name = path.name
    try:
        image.save(buffer, **options)
    except OSError as exc:  # Pillow's encoders report their failures as OSError
        raise PhongviewError(f"cannot write {path}: {exc}") from None
    return buffer.getvalue()


def channels_to_write(image: np.ndarray, keep_alpha: bool) -> np.ndarray:
    """``image`` C-contiguous, RGB where it is RGBA and its alpha is not to be kept. Decided
    by the render's setting, not by the pixels: a transparent render's frames stay RGBA when
    the model fills one of them. An opaque render's alpha is all 255; dropping it makes a PNG
    frame 15% smaller and a fifth faster to encode."""
    if image.ndim == 3 and image.shape[2] == 4 and not keep_alpha:
        image = image[..., :3]
    return np.ascontiguousarray(image)


def _png_colour(color_space: str) -> Any:
    """PNG chunks that say how the values encode light: sRGB (with the gAMA 1/2.2 that the
    PNG specification asks to accompany it) or linear (gAMA 1.0)."""
    from PIL.PngImagePlugin import PngInfo

    info = PngInfo()
    if color_space == "srgb":
        info.add(b"sRGB", b"\x00")  # rendering intent: perceptual
        info.add(b"gAMA", struct.pack(">I", 45455))
    else:
        info.add(b"gAMA", struct.pack(">I", 100000))
    return info


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scene`` to ``path`` atomically; its mesh path relative to the file's folder."""
    path = Path(path)
    write_atomic(path, scene_to_toml(scene, path.parent).encode("utf-8"))
